//! The library, the third stage: constraint [`family`] generators, [`preset`]s saying which
//! curves and how densely, the offline [`build`] into one SQLite file ([`store`]) with a k-d
//! tree per descriptor kind ([`index`]), and the opened [`atlas::Atlas`] answering k-NN
//! queries, checked in full by [`verify`]. It hands candidate entries to [`crate::query`].

pub mod atlas;
pub mod build;
pub mod family;
pub mod index;
pub mod preset;
pub mod store;
pub mod verify;
