//! `export --format`: the table formats (by extension), Reuleaux's HDF5 layout, or
//! ROS 2 messages in MCAP.

use super::export_mcap::McapArgs;
use anyhow::{Result, bail};
use dexspace::dexterity::DexterityMap;
use dexspace::formats::h5;
use dexspace::io::policy::Outputs;
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ExportFormat {
    /// x,y,z,D rows: `.csv` (header x,y,z,D) or `.npy` (N×4 float64), by extension.
    Table,
    /// Reuleaux's HDF5 reachability-map layout (`/Spheres/sphere_dataset`,
    /// `/Poses/poses_dataset`), for ROS tools; cubes with D > 0.
    Reuleaux,
    /// ROS 2 messages (CDR, schemas embedded) in an MCAP file, for Foxglove, RViz 2 and
    /// `ros2 bag`: the map as a MarkerArray, with --plan and --trajectory (docs/ros.md).
    Mcap,
}

#[derive(Debug, Clone, clap::Args)]
pub struct FormatArg {
    /// Output format.
    #[arg(long, value_enum, default_value_t = ExportFormat::Table)]
    format: ExportFormat,
    #[command(flatten)]
    mcap: McapArgs,
}

impl FormatArg {
    /// Protects every input the format's options name (before `--out` is judged), and
    /// refuses options the format does not read.
    pub fn protect_inputs(&self, outputs: &Outputs) -> Result<()> {
        if self.format != ExportFormat::Mcap
            && let Some(option) = self.mcap.given()
        {
            bail!("{option} applies only to --format mcap");
        }
        self.mcap.protect_inputs(outputs);
        Ok(())
    }

    /// Writes `map` (read from `map_path`) to `out` by `outputs` when the format is not
    /// a table; `Ok(false)` leaves it to the caller.
    pub fn write_other(&self, map: &DexterityMap, map_path: &Path, out: &Path, outputs: &Outputs) -> Result<bool> {
        match self.format {
            ExportFormat::Table => Ok(false),
            ExportFormat::Reuleaux => {
                let set = map.attitudes();
                let counts = h5::write_reuleaux(out, map, set.rotations(), outputs)?;
                outln!(
                    "wrote {} spheres and {} poses (Reuleaux HDF5 layout) to {}",
                    counts.spheres,
                    counts.poses,
                    out.display()
                );
                Ok(true)
            }
            ExportFormat::Mcap => {
                self.mcap.write(map, map_path, out, outputs)?;
                Ok(true)
            }
        }
    }
}
