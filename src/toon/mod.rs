//! The paper's stage 5: toon-shaded lit geometry.

pub mod lab;
