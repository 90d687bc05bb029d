//! The scenario loader: any text gives a scenario or an error, never a panic,
//! an abort or a hang; an accepted scenario's derived quantities are finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("fuzz/scenario.toml");
    if let Ok(scn) = vs_sim::Scenario::from_str_at(text, path) {
        let _ = scn.run_name(path);
        let _ = scn.warnings();
        let floor = scn.noise_floor();
        assert!(
            floor.is_finite(),
            "accepted scenario with noise floor {floor}"
        );
    }
});
