//! `xacro`: expand a `.xacro` robot description into a plain URDF file, without ROS.

use super::args::XacroArgs;
use anyhow::Result;
use dexspace::io::policy::{OutputKind, Outputs, Sink};
use dexspace::model::xacro;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub(crate) struct XacroCmd {
    /// The xacro file (e.g. robot.urdf.xacro).
    file: PathBuf,
    #[command(flatten)]
    xacro: XacroArgs,
    /// Output URDF file (`-`: standard output).
    #[arg(long, default_value = "-")]
    out: PathBuf,
}

impl XacroCmd {
    pub(crate) fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        outputs.protect(&self.file);
        super::args::output_path(&self.out, "--out", outputs)?;
        let expansion = xacro::expand_file(&self.file, &self.xacro.options()?)?;
        // Every file the expansion read (includes too) is an input no output replaces.
        for p in &expansion.inputs {
            outputs.protect(p);
        }
        outputs.write(&self.out, OutputKind::Urdf, |w| w.write_all(expansion.urdf.as_bytes()))?;
        if self.out.as_os_str() != "-" {
            errln!(
                "wrote {} ({} bytes of URDF from {} xacro file{})",
                self.out.display(),
                expansion.urdf.len(),
                expansion.inputs.len(),
                if expansion.inputs.len() == 1 { "" } else { "s" }
            );
        }
        Ok(ExitCode::SUCCESS)
    }
}
