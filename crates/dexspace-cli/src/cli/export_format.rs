//! `export --format`: the table formats (by extension) or Reuleaux's HDF5 layout.

use anyhow::Result;
use dexspace::dexterity::DexterityMap;
use dexspace::formats::h5;
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ExportFormat {
    /// x,y,z,D rows: `.csv` (header x,y,z,D) or `.npy` (N×4 float64), by extension.
    Table,
    /// Reuleaux's HDF5 reachability-map layout (`/Spheres/sphere_dataset`,
    /// `/Poses/poses_dataset`), for ROS tools; cubes with D > 0.
    Reuleaux,
}

#[derive(Debug, Clone, clap::Args)]
pub struct FormatArg {
    /// Output format.
    #[arg(long, value_enum, default_value_t = ExportFormat::Table)]
    format: ExportFormat,
}

impl FormatArg {
    /// Writes `map` when the format is not a table; `Ok(false)` leaves it to the caller.
    pub fn write_other(&self, map: &DexterityMap, out: &Path) -> Result<bool> {
        match self.format {
            ExportFormat::Table => Ok(false),
            ExportFormat::Reuleaux => {
                let set = map.attitudes();
                let counts = h5::write_reuleaux(out, map, set.rotations())?;
                outln!(
                    "wrote {} spheres and {} poses (Reuleaux HDF5 layout) to {}",
                    counts.spheres,
                    counts.poses,
                    out.display()
                );
                Ok(true)
            }
        }
    }
}
