//! The `vs-sim` command line (clap).

use crate::error::SimError;
use crate::record::log::RunSummary;
use crate::report::run_dir::write_suite;
use crate::scenario::bundled::{CAMPAIGNS, SCENARIOS, resolve_scenario};
use crate::sim::Simulation;
use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};

/// Visual servoing with missing features: the paper's experiments and your own
/// scenarios.
///
/// Without a command, the bundled paper suite runs (`vs-sim list` shows it).
/// Scenarios and campaigns are given as files or by the name of a bundled one.
#[derive(Debug, Parser)]
#[command(
    name = "vs-sim",
    version,
    about,
    after_help = EXIT_CODES,
    args_conflicts_with_subcommands = true
)]
pub(crate) struct Cli {
    /// Where and how the suite writes (without a command).
    #[command(flatten)]
    pub output: RunOutputArgs,
    /// What to do.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The outputs of `run` and of the suite.
#[derive(Debug, Args)]
pub(crate) struct RunOutputArgs {
    /// Output directory.
    #[arg(long, default_value = "vs-sim-out")]
    pub out: PathBuf,
    /// Skip the figures (CSV and JSON only).
    #[arg(long)]
    pub no_figures: bool,
    /// No progress bar, no table.
    #[arg(long, short)]
    pub quiet: bool,
    /// Figure width, px (the height follows; SVG and PNG).
    #[arg(long, default_value_t = crate::figures::DEFAULT_WIDTH)]
    pub figure_width: u32,
    /// Resolution of the figures, dots per inch: text and lines are drawn at
    /// dpi / 100 times their size at 100 dpi.
    #[arg(long, default_value_t = crate::figures::DEFAULT_DPI)]
    pub dpi: u32,
    /// Image-space axes (image plane, feature errors) in normalized
    /// coordinates instead of pixels.
    #[arg(long)]
    pub normalized: bool,
}

/// The outputs of `campaign` and `merge`.
#[derive(Debug, Args)]
pub(crate) struct CampaignOutputArgs {
    /// Output directory [default: vs-sim-out/campaign-<name>, with
    /// -shard-<i>-of-<n> for a slice].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Skip the plots (CSV, JSON and the table only).
    #[arg(long)]
    pub no_figures: bool,
    /// No progress bar, no table.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub(crate) enum Command {
    /// Run scenarios: files, or names of bundled scenarios.
    Run {
        /// Scenario files (TOML) or bundled names (`vs-sim list`).
        #[arg(required = true, value_name = "FILE|NAME")]
        scenarios: Vec<PathBuf>,
        /// Outputs.
        #[command(flatten)]
        output: RunOutputArgs,
    },
    /// List the bundled scenarios and campaigns, with where each comes from.
    List,
    /// Print a bundled scenario or campaign, to start one's own from.
    Show {
        /// The bundled name (`vs-sim list`).
        name: String,
    },
    /// Validate scenarios without running them (files or bundled names).
    Check {
        /// Scenario files (TOML) or bundled names.
        #[arg(required = true, value_name = "FILE|NAME")]
        scenarios: Vec<PathBuf>,
        /// Print nothing but errors.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Run a comparison campaign (docs/campaign.md): a file or a bundled name.
    Campaign {
        /// Campaign file (TOML) or bundled name (`vs-sim list`).
        #[arg(value_name = "FILE|NAME")]
        campaign: PathBuf,
        /// Number of episodes, replacing the file's `episodes`.
        #[arg(long)]
        episodes: Option<usize>,
        /// Campaign seed, replacing the file's `seed`.
        #[arg(long)]
        seed: Option<u64>,
        /// Run one slice `i/n` (1-based) of the episodes, for a job scheduler.
        #[arg(long)]
        shard: Option<String>,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Outputs.
        #[command(flatten)]
        output: CampaignOutputArgs,
    },
    /// Combine campaign shards (their directories or episodes.csv files).
    Merge {
        /// Shard directories or their episodes.csv.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Outputs.
        #[command(flatten)]
        output: CampaignOutputArgs,
    },
}

/// The exit codes, as `--help` prints them.
pub(crate) const EXIT_CODES: &str = "Exit codes:
  0  every run ended as its scenario expects (`expect`; default: converged with the real camera
     on target) (campaign, merge, check, list, show: done)
  1  some run did not end as its scenario expects (the table shows its outcome and why)
  2  bad input or an I/O error (nothing is written when an input is bad)";

/// What a command ended with, as the process's exit code ([`EXIT_CODES`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Verdict {
    /// Exit code 0.
    Done,
    /// Exit code 1: some run did not end as its scenario expects.
    NotConverged,
}

impl Verdict {
    /// The exit code.
    pub(crate) fn code(self) -> u8 {
        match self {
            Verdict::Done => 0,
            Verdict::NotConverged => 1,
        }
    }
}

/// The subcommands' names, for suggestions.
const COMMANDS: [&str; 6] = ["run", "list", "show", "check", "campaign", "merge"];

/// Parses the arguments: clap's errors, with a suggestion added for a
/// mistyped subcommand that clap's own similarity test misses (`rnu` for
/// `run`: a swap of two letters); `--help` and `--version` print and exit 0,
/// errors exit 2.
pub(crate) fn parse() -> Cli {
    use clap::error::{ContextKind, ContextValue, ErrorKind};
    match Cli::try_parse() {
        Ok(cli) => cli,
        Err(mut e) => {
            if e.kind() == ErrorKind::InvalidSubcommand
                && e.get(ContextKind::SuggestedSubcommand).is_none()
                && let Some(ContextValue::String(word)) = e.get(ContextKind::InvalidSubcommand)
                && let Some(c) = crate::scenario::bundled::closest(word, &COMMANDS)
            {
                e.insert(
                    ContextKind::SuggestedSubcommand,
                    ContextValue::String(c.to_string()),
                );
            }
            e.exit()
        }
    }
}

/// The `vs-sim` program: parses the arguments, runs, prints an error to
/// stderr; the exit code is 0 when done, 1 when some run did not end as its
/// scenario expects, 2 for bad input or an I/O error (`vs-sim --help`).
pub fn main() -> std::process::ExitCode {
    crate::report::interrupt::install();
    match try_main() {
        Ok(verdict) => std::process::ExitCode::from(verdict.code()),
        Err(e) => {
            eprintln!("vs-sim: error: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

/// Parses the arguments and runs; the error is printed by [`main`] (exit code 2).
fn try_main() -> Result<Verdict, SimError> {
    let cli = parse();
    let done = |r: Result<(), SimError>| r.map(|()| Verdict::Done);
    match &cli.command {
        None => {
            let names: Vec<PathBuf> = SCENARIOS.iter().map(|f| PathBuf::from(f.name)).collect();
            run_scenarios(&cli.output, &names)
        }
        Some(Command::Run { scenarios, output }) => run_scenarios(output, scenarios),
        Some(Command::List) => {
            print!("{}", list_text());
            Ok(Verdict::Done)
        }
        Some(Command::Show { name }) => {
            let file = crate::scenario::bundled::scenario(name)
                .or_else(|| crate::scenario::bundled::campaign(name))
                .ok_or_else(|| {
                    let all: Vec<_> = SCENARIOS.iter().chain(&CAMPAIGNS).copied().collect();
                    crate::scenario::bundled::unknown(name, "scenario or campaign", &all)
                })?;
            print!("{}", file.text);
            Ok(Verdict::Done)
        }
        Some(Command::Campaign {
            campaign,
            episodes,
            seed,
            shard,
            threads,
            output,
        }) => done(crate::campaign::cli_campaign(
            &crate::campaign::CampaignArgs {
                campaign,
                episodes: *episodes,
                seed: *seed,
                shard: shard.as_deref(),
                threads: *threads,
            },
            output.out.as_deref(),
            output.quiet,
            !output.no_figures,
        )),
        Some(Command::Merge { files, output }) => done(crate::campaign::cli_merge(
            files,
            output.out.as_deref(),
            output.quiet,
            !output.no_figures,
        )),
        Some(Command::Check { scenarios, quiet }) => {
            for f in scenarios {
                let (scn, path) = resolve_scenario(f)?;
                scn.check_stand_alone(&path)?;
                Simulation::new(&scn, &path)?.check_start(&path)?;
                let warnings = scn.warnings();
                for w in &warnings {
                    eprintln!("vs-sim: warning: {}: {w}", path.display());
                }
                if !quiet {
                    println!("{}: ok ({})", f.display(), scn.run_name(&path));
                }
            }
            Ok(Verdict::Done)
        }
    }
}

/// The text of `vs-sim list`: every bundled scenario and campaign, its source
/// file and the first line of its description, in lines of at most 100 columns.
pub(crate) fn list_text() -> String {
    let mut out = String::new();
    let width = SCENARIOS
        .iter()
        .chain(&CAMPAIGNS)
        .map(|f| f.name.len())
        .max()
        .unwrap_or(0);
    let section =
        |out: &mut String, title: &str, files: &[crate::scenario::bundled::BundledFile]| {
            out.push_str(title);
            out.push('\n');
            // name column, then the description wrapped in the remaining columns
            let indent = " ".repeat(width + 4);
            for f in files {
                let desc = crate::report::suite::wrap(
                    &f.description(),
                    crate::report::suite::TABLE_WIDTH - width - 4,
                    0,
                );
                for (k, line) in desc.lines().chain(std::iter::once("")).enumerate() {
                    if k == 0 {
                        out.push_str(&format!("  {:width$}  {line}\n", f.name));
                    } else if !line.is_empty() {
                        out.push_str(&format!("{indent}{line}\n"));
                    }
                }
                out.push_str(&format!("{indent}from {}\n", f.source));
            }
        };
    section(
        &mut out,
        "Bundled scenarios (vs-sim run NAME, vs-sim show NAME):",
        &SCENARIOS,
    );
    out.push('\n');
    section(
        &mut out,
        "Bundled campaigns (vs-sim campaign NAME, vs-sim show NAME):",
        &CAMPAIGNS,
    );
    out.push_str(
        "\nThey are compiled into this binary from the source tree's files named above;\n\
         `vs-sim show NAME > my.toml` starts a scenario of one's own.\n",
    );
    out
}

fn progress(quiet: bool, len: usize) -> ProgressBar {
    let pb = ProgressBar::new(len as u64);
    if quiet {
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

/// Validates every scenario first (nothing is written if one is bad), then
/// runs them, writes their outputs and the suite's summary and index, and
/// prints the comparison table. Warnings (an `eps` below the noise floor) go
/// to stderr before anything runs.
fn run_scenarios(opts: &RunOutputArgs, scenarios: &[PathBuf]) -> Result<Verdict, SimError> {
    let figures = crate::figures::FigureOptions {
        width: opts.figure_width,
        dpi: opts.dpi,
        normalized: opts.normalized,
    };
    figures.validate()?;
    crate::report::atomic::check_out_dir(&opts.out)?;
    let mut sims: Vec<(Simulation, PathBuf)> = Vec::with_capacity(scenarios.len());
    for f in scenarios {
        let (scn, path) = resolve_scenario(f)?;
        scn.check_stand_alone(&path)?;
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
        crate::report::atomic::check_replaceable(&opts.out.join(&sim.name))?;
        for w in scn.warnings() {
            eprintln!("vs-sim: warning: {}: {w}", path.display());
        }
        sims.push((sim, path));
    }
    // the suite's own files, in a directory the user made
    crate::report::atomic::check_files_replaceable(
        &opts.out,
        crate::scenario::limits::SUITE_FILES,
    )?;
    std::fs::create_dir_all(&opts.out).map_err(|e| SimError::write_io(&opts.out, e))?;
    let pb = progress(opts.quiet, sims.len());
    let mut summaries: Vec<RunSummary> = Vec::with_capacity(sims.len());
    for (sim, _) in sims {
        pb.set_message(sim.name.clone());
        let (out, _) = crate::report::run_dir::stream_run(
            &opts.out,
            &sim,
            (!opts.no_figures).then_some(&figures),
        )?;
        summaries.push(out.summary);
        pb.inc(1);
    }
    pb.finish_and_clear();
    write_suite(&opts.out, &summaries)?;
    if !opts.quiet {
        print!("{}", crate::report::suite::comparison_table(&summaries));
        println!(
            "{}",
            crate::report::suite::wrap(
                crate::report::suite::TABLE_LEGEND,
                crate::report::suite::TABLE_WIDTH,
                0
            )
        );
        println!("outputs in {}", display(&opts.out));
    }
    Ok(if summaries.iter().all(RunSummary::as_expected) {
        Verdict::Done
    } else {
        Verdict::NotConverged
    })
}

fn display(p: &Path) -> String {
    p.display().to_string()
}
