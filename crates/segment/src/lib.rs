//! Body-part segmentation and symmetry-aware alignment.
