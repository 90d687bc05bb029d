//! Fixed-length arrays of numbers in the input files, read with their exact
//! length: a 7-element pose or a 4-element point is an error naming the line
//! and the key, not a silent truncation.

use serde::de::{Deserialize, Deserializer, Error};

fn exact<E: Error, const N: usize>(v: &[f64]) -> Result<[f64; N], E> {
    <[f64; N]>::try_from(v).map_err(|_| {
        E::invalid_length(
            v.len(),
            &format!("an array of exactly {N} numbers").as_str(),
        )
    })
}

/// `[f64; N]` of exactly `N` numbers.
pub(crate) fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    exact(&v)
}

/// `Option<[f64; N]>` of exactly `N` numbers when present.
pub(crate) fn opt_array<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f64; N]>, D::Error> {
    match Option::<Vec<f64>>::deserialize(d)? {
        Some(v) => exact(&v).map(Some),
        None => Ok(None),
    }
}

/// `Vec<[f64; N]>`, each of exactly `N` numbers.
pub(crate) fn vec_of<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Vec<[f64; N]>, D::Error> {
    let v = Vec::<Vec<f64>>::deserialize(d)?;
    v.iter().map(|p| exact(p)).collect()
}

#[cfg(test)]
mod tests {
    #[derive(Debug, serde::Deserialize)]
    struct T {
        #[serde(deserialize_with = "super::array")]
        pose: [f64; 6],
        #[serde(default, deserialize_with = "super::opt_array")]
        range: Option<[f64; 2]>,
        #[serde(default, deserialize_with = "super::vec_of")]
        points: Vec<[f64; 3]>,
    }

    #[test]
    fn lengths_are_exact() {
        let ok: Result<T, _> =
            toml::from_str("pose = [1, 2, 3, 4, 5, 6]\nrange = [0, 1]\npoints = [[1, 2, 3]]");
        let t = ok.unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            (t.pose.len(), t.range.map(|r| r.len()), t.points.len()),
            (6, Some(2), 1)
        );
        for bad in [
            "pose = [1, 2, 3, 4, 5, 6, 7]",
            "pose = [1, 2, 3, 4, 5]",
            "pose = [1, 2, 3, 4, 5, 6]\nrange = [0, 1, 2]",
            "pose = [1, 2, 3, 4, 5, 6]\npoints = [[1, 2, 3, 4]]",
            "pose = [1, 2, 3, 4, 5, 6]\npoints = [[1, 2]]",
        ] {
            let e = toml::from_str::<T>(bad)
                .map(|_| ())
                .err()
                .map(|e| e.to_string());
            let e = e.unwrap_or_else(|| panic!("accepted: {bad}"));
            assert!(e.contains("exactly") && e.contains("line"), "{bad}: {e}");
        }
    }
}
