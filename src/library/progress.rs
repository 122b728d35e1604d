//! What a library build, or a count of its yields, reports while it runs.

use crate::shape::descriptor::DescriptorKind;

/// What a build reports while it runs.
#[derive(Clone, Copy, Debug)]
pub enum BuildEvent<'a> {
    /// A family starts; `expected` entries when known.
    Family {
        /// Family name.
        name: &'a str,
        /// Entries expected.
        expected: Option<usize>,
    },
    /// The current family has this many entries so far.
    Entries(usize),
    /// Building and storing the tree of one descriptor kind.
    Indexing(DescriptorKind),
}
