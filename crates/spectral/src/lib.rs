//! Spectral and geodesic core: operators, eigensolver, descriptors, geodesics, geometry.
