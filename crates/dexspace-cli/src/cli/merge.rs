//! `merge`: shard parts back into the file(s) an unsharded run writes — map parts
//! (`.dexmap` shard files) into one map, survey part folders into the survey's files.

use anyhow::{Context, Result, bail};
use dexspace::dexterity::mapfile;
use dexspace::dexterity::shard::{self, MapShard};
use dexspace::io::policy::Outputs;
use dexspace::survey;
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub(crate) struct MergeCmd {
    /// The merged map file (.dexmap) for map parts, or the survey's output folder
    /// (created if missing) for survey part folders.
    #[arg(long)]
    out: PathBuf,
    /// Every part: the shard files of `map --shard`, or the folders of `survey --shard`.
    #[arg(required = true, value_name = "PART")]
    parts: Vec<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

impl MergeCmd {
    pub(crate) fn run(self, outputs: &Outputs) -> Result<ExitCode> {
        let dirs = self.parts.iter().filter(|p| p.is_dir()).count();
        if dirs == self.parts.len() {
            return self.merge_survey(outputs);
        }
        if let Some(missing) = self.parts.iter().find(|p| !p.exists()) {
            bail!("{}: no such part", missing.display());
        }
        if dirs > 0 {
            bail!("PART: give either map shard files or survey part folders, not both");
        }
        self.merge_maps(outputs)
    }

    fn merge_maps(&self, outputs: &Outputs) -> Result<ExitCode> {
        self.parts.iter().for_each(|p| outputs.protect(p));
        super::args::output_path(&self.out, "--out", outputs)?;
        let started = std::time::Instant::now();
        let mut parts = Vec::with_capacity(self.parts.len());
        for path in &self.parts {
            parts.push((path.clone(), MapShard::load(path)?));
        }
        let map = shard::merge(&parts)?;
        mapfile::save(&map, &self.out, outputs)?;
        let seconds = started.elapsed().as_secs_f64();
        if self.json {
            let mut value = serde_json::to_value(super::map::MapSummary::new(&map, seconds))?;
            value["parts"] = json!(parts.len());
            outln!("{value}");
        } else {
            outln!(
                "merged {} shards of `{}`: {} workspace cubes, {} attitudes, mean D {:.4} ({seconds:.2} s)",
                parts.len(),
                map.robot(),
                map.len(),
                map.attitude_count(),
                map.mean_dexterity()
            );
            outln!("wrote {}", self.out.display());
        }
        Ok(ExitCode::SUCCESS)
    }

    fn merge_survey(&self, outputs: &Outputs) -> Result<ExitCode> {
        self.parts
            .iter()
            .for_each(|dir| outputs.protect(survey::part::part_path(dir)));
        if self.out.exists() && !self.out.is_dir() {
            bail!(
                "--out `{}`: not a directory (survey parts merge into a folder)",
                self.out.display()
            );
        }
        let result = survey::part::merge(&self.parts)?;
        std::fs::create_dir_all(&self.out)
            .with_context(|| format!("--out `{}`: cannot create the directory", self.out.display()))?;
        let files = super::survey::write_outputs_with_curve(&self.out, &result, outputs)?;
        super::survey::warn_degenerate(&result);
        if self.json {
            let mut value = super::survey::survey_json(&result);
            value["files"] = json!(files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>());
            value["parts"] = json!(self.parts.len());
            outln!("{value}");
        } else {
            outln!("merged {} survey parts", self.parts.len());
            super::survey::print_summary(&result, &files);
        }
        Ok(ExitCode::SUCCESS)
    }
}
