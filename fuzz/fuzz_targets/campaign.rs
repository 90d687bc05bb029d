//! The campaign loader: the spec's text, checked against a bundled base
//! scenario when it parses, and the same bytes as a `--shard` value. Errors,
//! never a panic, an abort or a hang.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use std::sync::OnceLock;

fn base() -> &'static vs_sim::Scenario {
    static BASE: OnceLock<vs_sim::Scenario> = OnceLock::new();
    BASE.get_or_init(
        || match vs_sim::bundled::load_scenario("free-a-reference") {
            Ok((scn, _)) => scn,
            Err(e) => panic!("bundled base scenario: {e}"),
        },
    )
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = vs_sim::campaign::Shard::parse(text);
    let path = Path::new("fuzz/campaign.toml");
    if let Ok(spec) = vs_sim::campaign::CampaignSpec::from_str_at(text, path) {
        let _ = spec.campaign_name(path);
        let _ = spec.base_path(path);
        if spec.validate_with_base(base(), path).is_ok() {
            let _ = spec.parsed_strategies();
        }
    }
});
