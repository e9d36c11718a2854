//! Output formats of results above the map: tables for numpy and pandas (CSV and
//! `.npy`), the plan CSV, the map in Reuleaux's HDF5 layout (written by [`hdf5`]), and the map, plans and a
//! trajectory as ROS 2 messages in an MCAP file (feature `mcap`). Every file goes
//! through the policies of [`crate::io`]; the map's own file format is
//! `dexterity::mapfile`.

pub mod cdr;
pub mod export;
pub mod h5;
pub mod hdf5;
#[cfg(feature = "mcap")]
pub mod mcap;
#[cfg(feature = "mcap")]
pub mod mcap_records;
pub mod plan_csv;
pub mod ros2;
