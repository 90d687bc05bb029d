//! The bundled scenarios and campaigns, compiled into the crate from
//! `crates/vs-sim/scenarios/` and `crates/vs-sim/campaigns/` (the files stay
//! the source: edit them, rebuild). `vs-sim run NAME`, `vs-sim campaign NAME`
//! and `vs-sim show NAME` find them by name, so an installed binary needs no
//! source tree. The bundled robots' URDFs are compiled into vs-robot
//! ([`vs_robot::BundledRobot::urdf`]).

use crate::error::SimError;
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};

/// A file compiled into the binary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BundledFile {
    /// The name it is run by (the file's stem).
    pub name: &'static str,
    /// Where it comes from: its path in the source tree, from the workspace root.
    pub source: &'static str,
    /// Its text.
    pub text: &'static str,
}

macro_rules! bundled {
    ($dir:literal, $name:literal) => {
        BundledFile {
            name: $name,
            source: concat!("crates/vs-sim/", $dir, "/", $name, ".toml"),
            text: include_str!(concat!("../../", $dir, "/", $name, ".toml")),
        }
    };
}

/// The bundled scenarios, in the order the suite (`vs-sim` without a
/// command) runs them.
pub const SCENARIOS: [BundledFile; 12] = [
    bundled!("scenarios", "paper-a-reference"),
    bundled!("scenarios", "paper-b-fov-image-correction"),
    bundled!("scenarios", "paper-b-fov-pose-correction"),
    bundled!("scenarios", "paper-b-sheet"),
    bundled!("scenarios", "paper-c-eye-to-hand-grasp"),
    bundled!("scenarios", "free-a-reference"),
    bundled!("scenarios", "free-b-fov-image-correction"),
    bundled!("scenarios", "free-b-fov-pose-correction"),
    bundled!("scenarios", "mpc-b-eye-in-hand"),
    bundled!("scenarios", "mpc-b-free"),
    bundled!("scenarios", "mpc-b-sheet"),
    bundled!("scenarios", "mpc-c-eye-to-hand"),
];

/// The bundled campaigns (their `base` names a bundled scenario).
pub const CAMPAIGNS: [BundledFile; 2] = [
    bundled!("campaigns", "paper-conclusion"),
    bundled!("campaigns", "perf-10k"),
];

impl BundledFile {
    /// The path that names it in errors and outputs: `bundled/<name>.toml`
    /// (its stem is the run name; no file is read there).
    pub fn path(&self) -> PathBuf {
        Path::new("bundled").join(format!("{}.toml", self.name))
    }

    /// The first line of its `description` (empty when it has none).
    pub fn description(&self) -> String {
        // only `description` is read; the rest is validated where it is run
        toml::from_str::<toml::Table>(self.text)
            .ok()
            .and_then(|t| {
                t.get("description")
                    .and_then(|d| d.as_str())
                    .and_then(|d| d.lines().next())
                    .map(str::to_string)
            })
            .unwrap_or_default()
    }
}

/// The path of a bundled scenario's source file in this crate's source tree
/// (for tests and benches that read the files; an installed program uses the
/// compiled-in text).
pub fn source_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(format!("{name}.toml"))
}

/// The bundled scenario of that name (a trailing `.toml` is accepted).
pub fn scenario(name: &str) -> Option<&'static BundledFile> {
    let name = name.strip_suffix(".toml").unwrap_or(name);
    SCENARIOS.iter().find(|f| f.name == name)
}

/// The bundled campaign of that name (a trailing `.toml` is accepted).
pub fn campaign(name: &str) -> Option<&'static BundledFile> {
    let name = name.strip_suffix(".toml").unwrap_or(name);
    CAMPAIGNS.iter().find(|f| f.name == name)
}

/// A bundled scenario, parsed and validated.
///
/// ```
/// let (scn, path) = vs_sim::bundled::load_scenario("paper-a-reference").unwrap();
/// assert_eq!(scn.run_name(&path), "paper-a-reference");
/// assert!(vs_sim::bundled::load_scenario("paper-z").is_err());
/// ```
///
/// # Errors
///
/// [`SimError::Invalid`] when no bundled scenario has that name (the message
/// lists them); a parse error of the bundled text (a test keeps them valid).
pub fn load_scenario(name: &str) -> Result<(Scenario, PathBuf), SimError> {
    let file = scenario(name).ok_or_else(|| unknown(name, "scenario", &SCENARIOS))?;
    let path = file.path();
    Ok((Scenario::from_str_at(file.text, &path)?, path))
}

/// The error for a name that is neither a file nor a bundled name, with the
/// closest bundled name when one is near.
pub(crate) fn unknown(name: &str, what: &str, known: &[BundledFile]) -> SimError {
    let names: Vec<&str> = known.iter().map(|f| f.name).collect();
    let hint = closest(name, &names).map_or_else(String::new, |c| format!("did you mean `{c}`? "));
    SimError::Invalid {
        path: PathBuf::from(name),
        key: "<command line>".to_string(),
        reason: format!(
            "no such file, and no bundled {what} of that name; {hint}(bundled: {}; `vs-sim list` describes them)",
            names.join(", ")
        ),
    }
}

/// The candidate nearest to `word` in optimal-string-alignment distance
/// (insertions, deletions, substitutions and swaps of neighbours), when it is
/// within a third of the word's length (at least 2 edits): a typo, not another word.
pub(crate) fn closest<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let limit = (word.chars().count() / 3).max(2);
    candidates
        .iter()
        .map(|c| (osa_distance(word, c), *c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// Optimal string alignment distance between `a` and `b` (characters).
fn osa_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    // d[i][j]: distance between a[..i] and b[..j]
    let mut d = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for j in 0..=b.len() {
        d[0][j] = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1)
                .min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = v;
        }
    }
    d[a.len()][b.len()]
}

/// A scenario from a file path when that file exists, else from the bundled
/// scenario of that name.
///
/// # Errors
///
/// As [`Scenario::from_file`] and [`load_scenario`].
pub(crate) fn resolve_scenario(arg: &Path) -> Result<(Scenario, PathBuf), SimError> {
    if arg.is_file() {
        return Scenario::from_file(arg);
    }
    match arg.to_str().and_then(scenario) {
        Some(f) => load_scenario(f.name),
        // neither: the file's own error (it names the path) when it looks like
        // a path, the list of bundled names otherwise
        None if arg.components().count() > 1 || arg.extension().is_some() => {
            Scenario::from_file(arg)
        }
        None => Err(unknown(&arg.to_string_lossy(), "scenario", &SCENARIOS)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_bundled_file_is_the_source_and_parses() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        for f in SCENARIOS.iter().chain(&CAMPAIGNS) {
            let on_disk = std::fs::read_to_string(root.join(f.source)).unwrap_or_default();
            assert_eq!(f.text, on_disk, "{} is {}", f.name, f.source);
            assert!(!f.description().is_empty(), "{} has a description", f.name);
        }
        for f in &SCENARIOS {
            assert!(load_scenario(f.name).is_ok(), "{}", f.name);
        }
        // every scenario file of the directory is bundled
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        let mut count = 0;
        for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if let Some(stem) = name.strip_suffix(".toml") {
                assert!(scenario(stem).is_some(), "{name} is not bundled");
                count += 1;
            }
        }
        assert_eq!(count, SCENARIOS.len());
    }

    #[test]
    fn unknown_names_list_the_bundled_ones_and_the_closest() {
        let e = load_scenario("paper-z").unwrap_err().to_string();
        assert!(
            e.contains("paper-a-reference") && e.contains("vs-sim list"),
            "{e}"
        );
        assert!(!e.contains("did you mean"), "{e}");
        let e = load_scenario("paper-a-refrence").unwrap_err().to_string();
        assert!(e.contains("did you mean `paper-a-reference`?"), "{e}");
        assert!(scenario("paper-a-reference.toml").is_some());
        assert_eq!(
            osa_distance("rnu", "run"),
            1,
            "a swap of neighbours is one edit"
        );
        assert_eq!(osa_distance("", "abc"), 3);
        assert_eq!(closest("chek", &["check", "campaign"]), Some("check"));
        assert_eq!(closest("xyz", &["run", "list"]), None);
    }
}
