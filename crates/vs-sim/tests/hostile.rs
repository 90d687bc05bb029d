//! The command line attacked as a hostile user would: the reproducers of the
//! hangs, the silently accepted inputs, the data loss and the misleading
//! messages found on the surfaces added last (docs/limits.md). Each test is
//! one finding; the expected behaviour is the promise that finding broke.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

mod common;
#[path = "common/good.rs"]
mod good;
use common::vs_sim;
use good::GOOD;
#[path = "common/hostile.rs"]
mod hostile;
use hostile::{s, signal, stderr, vs_sim_within};

fn mkfifo(path: &Path) {
    let st = Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("mkfifo runs");
    assert!(st.success(), "mkfifo {}", path.display());
}

/// A FIFO (or any file that is not a regular file) given where a scenario, a
/// campaign, a campaign's base or a URDF is read is refused at once, naming
/// it, instead of blocking forever in `open()`.
#[test]
fn fifos_are_refused_not_opened() {
    let root = common::scratch("hostile", "fifo");
    let fifo = root.join("pipe.toml");
    mkfifo(&fifo);
    let out = root.join("out");
    // a campaign whose base is the FIFO, and a scenario whose robot is one
    let campaign = root.join("c.toml");
    std::fs::write(
        &campaign,
        format!(
            "name = \"c\"\nbase = \"{}\"\nepisodes = 2\nseed = 1\nstrategies = [\"drop\"]\nmax_frames = 10\n",
            s(&fifo)
        ),
    )
    .expect("write");
    let urdf_fifo = root.join("robot.urdf");
    mkfifo(&urdf_fifo);
    let rig = root.join("rig.toml");
    std::fs::write(
        &rig,
        format!(
            "{GOOD}\n[rig]\nkind = \"eye_in_hand\"\nrobot = \"{}\"\nbase_link = \"b\"\ntip_link = \"t\"\nq0 = [0.0]\ne_m_c = [0.0, 0.0, 0.05, 0.0, 0.0, 0.0]\n",
            s(&urdf_fifo)
        ),
    )
    .expect("write");
    let cases: [Vec<&str>; 5] = [
        vec!["run", s(&fifo), "--out", s(&out)],
        vec!["check", s(&fifo)],
        vec!["campaign", s(&fifo), "--out", s(&out)],
        vec!["campaign", s(&campaign), "--out", s(&out)],
        vec!["check", s(&rig)],
    ];
    for args in cases {
        let o = vs_sim_within(&args, Duration::from_secs(30))
            .unwrap_or_else(|| panic!("vs-sim {args:?} hung on a FIFO"));
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains("not a regular file"), "{args:?}: {e}");
    }
    assert!(!out.exists(), "nothing is written for a refused input");
}

/// `--out` onto a directory vs-sim never wrote (no marker) that holds files
/// of the names a command writes: the command is refused before it writes,
/// the user's files are unchanged and no marker is added.
#[test]
fn foreign_out_directories_are_not_overwritten() {
    let root = common::scratch("hostile", "foreign-out");
    let scn = root.join("scn.toml");
    std::fs::write(&scn, GOOD).expect("write");
    // run: the suite's index.html and summary.json
    let out = root.join("run-out");
    std::fs::create_dir_all(&out).expect("mkdir");
    std::fs::write(out.join("index.html"), "mine").expect("write");
    std::fs::write(out.join("summary.json"), "mine too").expect("write");
    let o = vs_sim(["run", s(&scn), "--out", s(&out), "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("not written by vs-sim"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(out.join("index.html")).unwrap(),
        "mine"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("summary.json")).unwrap(),
        "mine too"
    );
    assert!(!out.join(".vs-sim-output").exists());
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 2, "nothing added");

    // campaign: episodes.csv and campaign.json
    let out = root.join("campaign-out");
    std::fs::create_dir_all(&out).expect("mkdir");
    std::fs::write(out.join("episodes.csv"), "my data").expect("write");
    let o = vs_sim([
        "campaign",
        "paper-conclusion",
        "--episodes",
        "2",
        "--out",
        s(&out),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("episodes.csv")).unwrap(),
        "my data"
    );
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1, "nothing added");

    // an empty directory made by the user is fine to write into
    let out = root.join("empty-out");
    std::fs::create_dir_all(&out).expect("mkdir");
    let o = vs_sim(["run", s(&scn), "--out", s(&out), "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(out.join("summary.json").is_file());
}

/// Run names that the suite's own files use are refused before anything is
/// written (a run named `index.html` was committed as a directory of that
/// name, and every later run into that `--out` failed).
#[test]
fn run_names_of_the_suite_files_are_refused() {
    let root = common::scratch("hostile", "reserved-names");
    for name in ["index.html", "summary.json"] {
        let scn = root.join(format!("{name}.toml"));
        std::fs::write(&scn, format!("name = \"{name}\"\n{GOOD}")).expect("write");
        let out = root.join("out");
        let o = vs_sim(["run", s(&scn), "--out", s(&out), "--quiet"]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains("`name`"), "{name}: {}", stderr(&o));
        assert!(!out.join(name).exists(), "{name}");
    }
}

/// Keys that were silently ignored are refused, naming the key.
#[test]
fn ignored_keys_are_refused() {
    let root = common::scratch("hostile", "ignored-keys");
    let cases = [
        // an unknown key in [control] (serde's deny_unknown_fields does not
        // work through `flatten`)
        ("gian", format!("{GOOD}\n[control]\ngian = 0.5\n")),
        // a key of the wrong type is named too
        ("gain", format!("{GOOD}\n[control]\ngain = 0.5\n")),
        // an [mpc] table under a law that is not mpc
        (
            "mpc",
            format!("{GOOD}\n[control]\nlaw = \"ibvs\"\n[mpc]\nnp = 10\n"),
        ),
    ];
    for (key, text) in cases {
        let scn = root.join(format!("{key}.toml"));
        std::fs::write(&scn, text).expect("write");
        let o = vs_sim(["check", s(&scn)]);
        assert_eq!(o.status.code(), Some(2), "{key}: {}", stderr(&o));
        assert!(stderr(&o).contains(key), "{key}: {}", stderr(&o));
    }
}

/// Every `[mpc]` size at its bound at once is refused when the scenario is
/// read (the product of the sizes and iterations bounds a frame's work),
/// instead of running for minutes a frame.
#[test]
fn mpc_work_is_bounded_when_read() {
    let root = common::scratch("hostile", "mpc-work");
    let scn = root.join("mpc.toml");
    let text = GOOD.replace(
        "prediction = \"image\"\ncorrection = \"image\"",
        "prediction = { pose = \"exact\" }\ncorrection = { image_pose = {} }",
    );
    std::fs::write(
        &scn,
        format!(
            "{text}\n[control]\nlaw = \"mpc\"\n[mpc]\nnp = 100\nnc = 100\nsqp_iterations = 50\nqp_iterations = 500\nscreen_slots = 10000\n"
        ),
    )
    .expect("write");
    let o = vs_sim_within(&["check", s(&scn)], Duration::from_secs(30)).expect("no hang");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("frame work"), "{}", stderr(&o));
    // A large configuration under the bound (vs-mpc's MAX_FRAME_WORK = 1e9)
    // passes: np = 80, nc = 8, sqp_iterations = 10, screen_slots = 300 is a
    // work of 6.7e8; 20 frames of the bundled mpc-b-free with these sizes ran
    // in 0.98 s (49 ms a frame, AMD EPYC, load about 3).
    let big = root.join("big.toml");
    std::fs::write(
        &big,
        format!(
            "{text}\n[control]\nlaw = \"mpc\"\n[mpc]\nnp = 80\nnc = 8\nsqp_iterations = 10\nscreen_slots = 300\n"
        ),
    )
    .expect("write");
    let o = vs_sim_within(&["check", s(&big)], Duration::from_secs(30)).expect("no hang");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// A URDF joint origin of 1e300 is refused naming the joint, not run to a
/// failure with a null error.
#[test]
fn urdf_origins_out_of_range_are_refused() {
    let root = common::scratch("hostile", "urdf-origin");
    let urdf = root.join("arm.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="arm">
  <link name="base"/><link name="l1"/><link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="1e300 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="fixed">
    <parent link="l1"/><child link="tool"/><origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
</robot>"#,
    )
    .expect("write");
    let scn = root.join("rig.toml");
    std::fs::write(
        &scn,
        format!(
            "{GOOD}\n[rig]\nkind = \"eye_in_hand\"\nrobot = \"{}\"\nbase_link = \"base\"\ntip_link = \"tool\"\nq0 = [0.0]\ne_m_c = [0.0, 0.0, 0.05, 0.0, 0.0, 0.0]\n",
            s(&urdf)
        ),
    )
    .expect("write");
    let o = vs_sim(["check", s(&scn)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("j1") && e.contains("origin"), "{e}");
}

/// Error messages say what failed: a write is not "cannot read", `merge`
/// names its argument, and a huge name is not echoed whole.
#[test]
fn messages_name_the_operation_and_stay_short() {
    let root = common::scratch("hostile", "messages");
    let scn = root.join("scn.toml");
    std::fs::write(&scn, GOOD).expect("write");
    // --out is a regular file: creating the directory fails
    let not_a_dir = root.join("file");
    std::fs::write(&not_a_dir, "x").expect("write");
    let o = vs_sim(["run", s(&scn), "--out", s(&not_a_dir), "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!stderr(&o).contains("cannot read"), "{}", stderr(&o));

    let o = vs_sim(["merge", "no-such-shard", "--out", s(&root.join("m"))]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no-such-shard"), "{}", stderr(&o));

    let long = "a".repeat(131_072);
    let scn_long = root.join("long.toml");
    std::fs::write(&scn_long, format!("name = \"{long}\"\n{GOOD}")).expect("write");
    let o = vs_sim(["check", s(&scn_long)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).len() < 4096,
        "{} bytes of message",
        stderr(&o).len()
    );
}

/// SIGINT or SIGTERM during a long run leaves no temporary directory behind,
/// and a later run into the same `--out` removes the ones a killed process
/// left (a process that no longer exists).
#[test]
fn interrupted_runs_leave_no_temporaries() {
    let root = common::scratch("hostile", "signals");
    let scn = root.join("long.toml");
    // never converges (eps 1e-300, below any reachable error): runs to its 10^6 frames
    std::fs::write(
        &scn,
        GOOD.replace("eps = 1e-4", "eps = 1e-300\nmax_iterations = 1000000"),
    )
    .expect("write");
    let out = root.join("out");
    for name in ["INT", "TERM"] {
        let child = Command::new(env!("CARGO_BIN_EXE_vs-sim"))
            .args(["run", s(&scn), "--out", s(&out), "--quiet"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("starts");
        std::thread::sleep(Duration::from_millis(1500));
        assert!(signal(&child, name), "kill -{name}");
        let o = child.wait_with_output().expect("wait");
        assert!(!o.status.success(), "{name}");
        let left: Vec<PathBuf> = std::fs::read_dir(&out)
            .map(|d| d.flatten().map(|e| e.path()).collect())
            .unwrap_or_default();
        assert!(
            left.iter().all(|p| !s(p).contains(".tmp-")),
            "{name}: {left:?}"
        );
    }
    // a temporary of a process that is gone (pid 0 is never a user process)
    std::fs::create_dir_all(out.join(".long.tmp-0-0")).expect("mkdir");
    std::fs::write(
        out.join(".long.tmp-0-0/.vs-sim-output"),
        "written by vs-sim\n",
    )
    .expect("w");
    std::fs::write(out.join(".long.tmp-0-0/log.csv"), "t\n").expect("w");
    let short = root.join("short.toml");
    std::fs::write(&short, format!("name = \"long\"\n{GOOD}")).expect("write");
    let o = vs_sim(["run", s(&short), "--out", s(&out), "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!out.join(".long.tmp-0-0").exists());
}
