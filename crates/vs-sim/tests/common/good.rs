//! The minimal scenario of the command-line tests (included by the test
//! files that use it: `#[path = "common/good.rs"] mod good;`).

/// A minimal scenario that converges in a few hundred frames: the paper's
/// 10 cm square 0.6 m away, a model equal to the truth, image prediction and
/// correction.
pub const GOOD: &str = r#"
[target]
points = [[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]]
c_m_o = [0.0, 0.0, 0.6, 0.0, 0.0, 0.1]
model_c_m_o = [0.0, 0.0, 0.6, 0.0, 0.0, 0.1]
[[task]]
desired_c_m_o = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]
[scheme]
prediction = "image"
correction = "image"
[stop]
eps = 1e-4
"#;
