//! `xacro`: expand a `.xacro` robot description into a plain URDF file, without ROS.

use super::args::XacroArgs;
use anyhow::Result;
use dexspace::io::policy::{self, OutputKind};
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
    pub(crate) fn run(self) -> Result<ExitCode> {
        super::args::output_path(&self.out, "--out")?;
        let expansion = xacro::expand_file(&self.file, &self.xacro.options()?)?;
        for p in &expansion.inputs {
            policy::note_input(p);
        }
        policy::write(&self.out, OutputKind::Urdf, |w| w.write_all(expansion.urdf.as_bytes()))?;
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
