//! Study kinds: each turns a [`crate::study::Study`] into plain result data. Figures and
//! templates only present that data.

pub mod atlas;
pub mod paper;
