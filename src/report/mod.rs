//! Reports, the last stage: what a designer reads and looks at — a path's descriptors and
//! spectra ([`describe`]), drawings of tasks and mechanisms ([`svg`]), a mechanism's DXF
//! drawing for CAD ([`dxf`]), PNG error maps and spectra ([`plot`], [`maps`]) and the
//! picture of a line-constraint mechanism ([`line_mechanism`]), the tables and pictures of
//! the descriptor comparison ([`compare`], chapter 9), the picture of a kinematic separation
//! ([`separation`], chapter 4), and the text tables of every other stage's answer ([`table`]).

pub mod analysis;
pub mod compare;
pub mod describe;
pub mod dxf;
pub mod line_mechanism;
pub mod manifold;
pub mod maps;
pub mod plot;
pub mod separation;
pub mod svg;
pub mod table;
