//! The URDF loader: any text gives a chain or an error naming the source,
//! never a panic, a stack overflow or a hang. The chain asked for runs from
//! the first declared link to the last, so that mutated files reach the tree
//! and joint checks, not only the parser.
#![no_main]

use libfuzzer_sys::fuzz_target;

/// The value of the first and last `<link name="...">` (a cheap scan; the
/// loader itself decides what the file declares).
fn first_and_last_link(text: &str) -> (&str, &str) {
    let mut names = text
        .split("<link name=\"")
        .skip(1)
        .filter_map(|rest| rest.split('"').next());
    let first = names.next().unwrap_or("base_link");
    let last = names.last().unwrap_or(first);
    (first, last)
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (base, tip) = first_and_last_link(text);
    if let Ok(chain) = vs_robot::Chain::from_urdf_str(text, base, tip) {
        let _ = chain.dof();
    }
});
