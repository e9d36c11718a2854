//! Output formats of results above the map: tables for numpy and pandas (CSV and
//! `.npy`), the plan CSV, and the map in Reuleaux's HDF5 layout. Every file goes
//! through the policies of [`crate::io`]; the map's own file format is
//! `dexterity::mapfile`.

pub mod export;
pub mod h5;
pub mod plan_csv;
