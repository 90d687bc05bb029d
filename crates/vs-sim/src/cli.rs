//! The `vs-sim` command line (clap).

use crate::error::SimError;
use crate::log::RunSummary;
use crate::output::{write_run, write_suite};
use crate::run::Simulation;
use crate::scenario::Scenario;
use crate::suite::{BUNDLED, bundled_path};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};

/// Visual servoing with missing features: the paper's experiments and your own
/// scenarios.
#[derive(Debug, Parser)]
#[command(name = "vs-sim", version, about, long_about = None, after_help = EXIT_CODES)]
pub struct Cli {
    /// Output directory.
    #[arg(long, global = true, default_value = "vs-sim-out")]
    pub out: PathBuf,
    /// No progress bar, no table.
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// Skip the figures (CSV and JSON only).
    #[arg(long, global = true)]
    pub no_figures: bool,
    /// What to do; without a command, the bundled paper suite runs.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run scenario files.
    Run {
        /// Scenario files (TOML).
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// List the bundled scenarios.
    List,
    /// Validate scenario files without running them.
    Check {
        /// Scenario files (TOML).
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Run a comparison campaign (docs/campaign.md); outputs in `--out`
    /// (default vs-sim-out/campaign-<name>).
    Campaign {
        /// Campaign file (TOML).
        file: PathBuf,
        /// Run one slice `i/n` (1-based) of the episodes, for a job scheduler.
        #[arg(long)]
        shard: Option<String>,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Combine campaign shards (their directories or episodes.csv files).
    Merge {
        /// Shard directories or their episodes.csv.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
}

/// The exit codes, as `--help` prints them.
pub const EXIT_CODES: &str = "Exit codes:
  0  every run converged with the real camera on target (campaign, merge, check, list, show: done)
  1  some run did not converge (the table shows its outcome and why)
  2  bad input or an I/O error (nothing is written when an input is bad)";

/// What a command ended with, as the process's exit code ([`EXIT_CODES`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Exit code 0.
    Done,
    /// Exit code 1: some run did not converge.
    NotConverged,
}

impl Verdict {
    /// The exit code.
    pub fn code(self) -> i32 {
        match self {
            Verdict::Done => 0,
            Verdict::NotConverged => 1,
        }
    }
}

/// Parses the arguments and runs; the error is printed by `main` (exit code 2).
pub fn try_main() -> Result<Verdict, SimError> {
    let cli = Cli::parse();
    let done = |r: Result<(), SimError>| r.map(|()| Verdict::Done);
    match &cli.command {
        None => {
            let files: Vec<PathBuf> = BUNDLED.iter().map(|n| bundled_path(n)).collect();
            run_files(&cli, &files)
        }
        Some(Command::Run { files }) => run_files(&cli, files),
        Some(Command::List) => {
            for name in BUNDLED {
                let path = bundled_path(name);
                let (scn, _) = Scenario::from_file(&path)?;
                println!(
                    "{name:32} {}",
                    scn.description
                        .as_deref()
                        .unwrap_or("")
                        .lines()
                        .next()
                        .unwrap_or("")
                );
            }
            Ok(Verdict::Done)
        }
        Some(Command::Campaign {
            file,
            shard,
            threads,
        }) => done(crate::campaign::cli_campaign(
            file,
            shard.as_deref(),
            *threads,
            &cli.out,
            cli.quiet,
            !cli.no_figures,
        )),
        Some(Command::Merge { files }) => done(crate::campaign::cli_merge(
            files,
            &cli.out,
            cli.quiet,
            !cli.no_figures,
        )),
        Some(Command::Check { files }) => {
            for f in files {
                let (scn, path) = Scenario::from_file(f)?;
                Simulation::new(&scn, &path)?.check_start(&path)?;
                if !cli.quiet {
                    println!("{}: ok ({})", f.display(), scn.run_name(&path));
                }
            }
            Ok(Verdict::Done)
        }
    }
}

fn progress(cli: &Cli, len: usize) -> ProgressBar {
    let pb = ProgressBar::new(len as u64);
    if cli.quiet {
        pb.set_draw_target(ProgressDrawTarget::hidden());
    } else {
        pb.set_draw_target(ProgressDrawTarget::stderr());
    }
    if let Ok(style) =
        ProgressStyle::with_template("{bar:30} {pos}/{len} {msg} [{elapsed} < {eta}]")
    {
        pb.set_style(style);
    }
    pb
}

/// Validates every file first (nothing is written if one is bad), then runs
/// them, writes their outputs and the suite's summary and index, and prints the
/// comparison table.
fn run_files(cli: &Cli, files: &[PathBuf]) -> Result<Verdict, SimError> {
    let mut sims: Vec<(Simulation, PathBuf)> = Vec::with_capacity(files.len());
    for f in files {
        let (scn, path) = Scenario::from_file(f)?;
        let sim = Simulation::new(&scn, &path)?;
        sim.check_start(&path)?;
        if let Some((_, first)) = sims.iter().find(|(s, _)| s.name == sim.name) {
            return Err(SimError::Invalid {
                path: path.clone(),
                key: "name".to_string(),
                reason: format!(
                    "`{}` is also the run name of {}: one would replace the other's outputs",
                    sim.name,
                    first.display()
                ),
            });
        }
        // an existing directory of that name that this program did not
        // write is refused now, before anything is written
        crate::output::check_replaceable(&cli.out.join(&sim.name))?;
        sims.push((sim, path));
    }
    std::fs::create_dir_all(&cli.out).map_err(|e| SimError::io(&cli.out, e))?;
    let pb = progress(cli, sims.len());
    let mut summaries: Vec<RunSummary> = Vec::with_capacity(sims.len());
    for (sim, _) in sims {
        pb.set_message(sim.name.clone());
        let out = sim.run(true)?;
        write_run(&cli.out, &out, sim.scenario(), !cli.no_figures)?;
        summaries.push(out.summary);
        pb.inc(1);
    }
    pb.finish_and_clear();
    write_suite(&cli.out, &summaries)?;
    if !cli.quiet {
        print!("{}", crate::report::comparison_table(&summaries));
        println!(
            "{}",
            crate::report::wrap(crate::report::TABLE_LEGEND, crate::report::TABLE_WIDTH, 0)
        );
        println!("outputs in {}", display(&cli.out));
    }
    Ok(if summaries.iter().all(|s| s.outcome.is_converged()) {
        Verdict::Done
    } else {
        Verdict::NotConverged
    })
}

fn display(p: &Path) -> String {
    p.display().to_string()
}
