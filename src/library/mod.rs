//! The library, the third stage: constraint [`family`] generators, [`preset`]s saying which
//! curves and how densely, the offline [`build`] of their described [`candidates`] (reporting
//! its [`progress`]) into one SQLite file ([`store`]) with a k-d
//! tree per descriptor kind ([`index`]) or into the [`shard`]s of a set ([`shard_set`]), each
//! shard started at its own range by a table of the families' [`yields`], and
//! the opened [`atlas::Atlas`] answering k-NN queries over a [`file::LibraryFile`] or a
//! shard set, checked in full by [`verify`]; an entry placed in a task's coordinates is a
//! [`mechanism::Mechanism`]. It hands candidate entries to [`crate::identify`] and
//! [`crate::query`]. Every file kinatlas writes follows the one rule of [`output`]: a new
//! path or a file of its kind, never a link or an input.

pub mod atlas;
pub mod build;
pub mod candidates;
pub mod family;
pub mod file;
pub mod index;
pub mod info;
pub mod mechanism;
pub mod output;
pub mod preset;
pub mod progress;
pub mod shard;
pub mod shard_set;
pub mod store;
pub mod verify;
pub mod yields;
