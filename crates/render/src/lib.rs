//! Software-rasterised pictures of meshes, landmarks and parts.
