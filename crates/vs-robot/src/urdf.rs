//! Loading a [`Chain`] from a URDF file with urdf-rs.
//!
//! The chain is the path through the kinematic tree between two named links:
//! from the base up to the deepest common ancestor of base and tip, then down
//! to the tip. The tree may branch (a gripper's fingers) and have a root above
//! the base (`world`); only the joints on the path matter, and they are
//! validated; the rest of the file is not.
//!
//! Per the URDF specification a joint's `<origin xyz rpy>` is the pose of the
//! child link in the parent link, `pMc = Trans(xyz) * Rz(yaw) Ry(pitch) Rx(roll)`,
//! and the joint moves the child by `J(q)` about (or along) `<axis>`, expressed
//! in the child frame: `pMc(q) = pMc * J(q)`. Moving axes are normalised (a zero
//! or non-finite one is an error); fixed joints' axes are ignored, never
//! normalised (`kinova.urdf` gives them `0 0 0`).

use crate::chain::Chain;
use crate::compiled::FastChain;
use crate::error::{Result, RobotError};
use crate::joint::JointType;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::path::Path;

/// Largest URDF accepted, bytes (16 MiB). The bundled models are 13 to 22
/// kB; a URDF references its meshes, it does not hold them. Checked before
/// the file is read (and again on the text read, for a file that grows).
pub const MAX_URDF_BYTES: u64 = 16 << 20;

/// Deepest element nesting of a URDF accepted. A URDF is at most five levels
/// deep (`robot/link/visual/geometry/mesh`); urdf-rs's XML reader recurses
/// once per level, and 20,000 levels overflow an 8 MiB stack, so the text is
/// scanned and refused above this depth before it reaches the parser.
pub const MAX_URDF_DEPTH: usize = 64;

/// The name reported for XML given as a string.
pub const STRING_SOURCE: &str = "<string>";

/// The rotation of a URDF `rpy`: `R = Rz(yaw) Ry(pitch) Rx(roll)` (fixed axes
/// x, y, z, in that order).
pub fn rotation_from_rpy(rpy: [f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rpy[2])
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), rpy[1])
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), rpy[0])
}

/// Largest component of a joint origin's `xyz`, metres: a robot link is
/// metres long; beyond this the chain's poses lose the precision the
/// servo's millimetres need (1e3 m, the bound of every distance in vs-sim).
pub const MAX_ORIGIN_M: f64 = 1e3;

/// Largest component of a joint origin's `rpy`, radians: 4 pi, twice a full
/// turn (URDFs write angles in `[-pi, pi]`, a few in `[0, 2 pi]`); beyond it
/// the angle is a typing error, not a rotation.
pub const MAX_ORIGIN_RAD: f64 = 4.0 * std::f64::consts::PI;

/// Why a joint origin is refused: a non-finite value, or a component beyond
/// [`MAX_ORIGIN_M`] or [`MAX_ORIGIN_RAD`].
fn check_origin(xyz: [f64; 3], rpy: [f64; 3]) -> core::result::Result<(), String> {
    if xyz.iter().chain(rpy.iter()).any(|v| !v.is_finite()) {
        return Err(format!("non-finite origin xyz {xyz:?} rpy {rpy:?}"));
    }
    if xyz.iter().any(|v| v.abs() > MAX_ORIGIN_M) || rpy.iter().any(|v| v.abs() > MAX_ORIGIN_RAD) {
        return Err(format!(
            "origin xyz {xyz:?} rpy {rpy:?} out of range (|xyz| <= {MAX_ORIGIN_M} m, \
             |rpy| <= {MAX_ORIGIN_RAD:.3} rad per component)"
        ));
    }
    Ok(())
}

/// The pose `pMc` of a URDF `<origin xyz rpy>`.
pub fn origin_to_isometry(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        rotation_from_rpy(rpy),
    )
}

impl Chain {
    /// Reads a URDF file and extracts the chain from `base_link` to `tip_link`.
    ///
    /// Errors name the file: [`RobotError::Io`] (missing or unreadable),
    /// [`RobotError::TooLarge`] (above [`MAX_URDF_BYTES`] or
    /// [`MAX_URDF_DEPTH`], refused before parsing),
    /// [`RobotError::Parse`] (malformed XML), [`RobotError::UnknownLink`],
    /// [`RobotError::NoPath`], [`RobotError::UnsupportedJoint`] (floating,
    /// planar, spherical or mimic joint on the path), [`RobotError::InvalidJoint`],
    /// [`RobotError::MalformedTree`].
    ///
    /// ```
    /// use vs_robot::{Chain, robots_dir};
    /// # fn main() -> Result<(), vs_robot::RobotError> {
    /// let ur5 = Chain::from_urdf_file(robots_dir().join("ur5_robot.urdf"), "base_link", "tool0")?;
    /// assert_eq!(ur5.dof(), 6);
    /// assert_eq!(ur5.joint_names()[0], "shoulder_pan_joint");
    /// # Ok(()) }
    /// ```
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        base_link: &str,
        tip_link: &str,
    ) -> Result<Chain> {
        use std::io::Read as _;
        let path = path.as_ref();
        let io = |e: std::io::Error| RobotError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        };
        // checked before `open`, which blocks forever on a FIFO with no writer
        if !std::fs::metadata(path).map_err(io)?.is_file() {
            return Err(RobotError::Io {
                path: path.to_path_buf(),
                reason: "not a regular file".to_string(),
            });
        }
        let file = std::fs::File::open(path).map_err(io)?;
        let too_large = |bytes: u64| RobotError::TooLarge {
            source_name: path.display().to_string(),
            reason: format!("{bytes} bytes, more than the {MAX_URDF_BYTES} accepted"),
        };
        let len = file.metadata().map_err(io)?.len();
        if len > MAX_URDF_BYTES {
            return Err(too_large(len));
        }
        let mut xml = String::new();
        file.take(MAX_URDF_BYTES + 1)
            .read_to_string(&mut xml)
            .map_err(io)?;
        if xml.len() as u64 > MAX_URDF_BYTES {
            return Err(too_large(xml.len() as u64));
        }
        from_xml(&xml, &path.display().to_string(), base_link, tip_link)
    }

    /// Parses URDF XML held in memory (errors name the source `"<string>"`).
    /// Text larger than [`MAX_URDF_BYTES`] or nested deeper than
    /// [`MAX_URDF_DEPTH`] is refused before parsing ([`RobotError::TooLarge`]).
    ///
    /// ```
    /// use vs_robot::Chain;
    /// let xml = r#"<robot name="r">
    ///   <link name="a"/><link name="b"/>
    ///   <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    ///     <origin xyz="0 0 1" rpy="0 0 0"/><axis xyz="0 0 2"/>
    ///     <limit lower="-1" upper="1" velocity="2" effort="1"/></joint>
    /// </robot>"#;
    /// let chain = Chain::from_urdf_str(xml, "a", "b").unwrap();
    /// assert_eq!(chain.dof(), 1);
    /// assert!((chain.axes()[0].z - 1.0).abs() < 1e-15); // normalised
    /// assert_eq!(chain.position_limits()[0], Some((-1.0, 1.0)));
    /// ```
    pub fn from_urdf_str(xml: &str, base_link: &str, tip_link: &str) -> Result<Chain> {
        from_xml(xml, STRING_SOURCE, base_link, tip_link)
    }
}

pub(crate) fn from_xml(
    xml: &str,
    source_name: &str,
    base_link: &str,
    tip_link: &str,
) -> Result<Chain> {
    check_size_and_depth(xml).map_err(|reason| RobotError::TooLarge {
        source_name: source_name.to_owned(),
        reason,
    })?;
    let robot = urdf_rs::read_from_string(xml).map_err(|e| RobotError::Parse {
        source_name: source_name.to_owned(),
        reason: e.to_string(),
    })?;
    build(&robot, source_name, base_link, tip_link)
}

/// Refuses XML text larger than [`MAX_URDF_BYTES`] or whose elements nest
/// deeper than [`MAX_URDF_DEPTH`], in one pass over the bytes without
/// recursion or allocation. The scan follows XML's lexical rules as far as
/// depth needs them: comments, CDATA sections, processing instructions and
/// declarations (`<!DOCTYPE ...>`, with an internal subset in brackets) open
/// no element; quoted attribute values may hold `>` and `/`; `<a/>` opens and
/// closes. It never under-counts the depth a conforming parser reaches before
/// its first error: an end tag that does not match is an error to the parser
/// at that point, so letting it close a level here cannot hide depth the
/// parser would descend into. Malformed text within the bounds is left to the
/// parser to report.
pub(crate) fn check_size_and_depth(xml: &str) -> std::result::Result<(), String> {
    if xml.len() as u64 > MAX_URDF_BYTES {
        return Err(format!(
            "{} bytes, more than the {MAX_URDF_BYTES} accepted",
            xml.len()
        ));
    }
    let b = xml.as_bytes();
    let find = |from: usize, pat: &[u8]| -> usize {
        b.get(from..)
            .and_then(|rest| rest.windows(pat.len()).position(|w| w == pat))
            .map_or(b.len(), |k| from + k + pat.len())
    };
    let (mut i, mut depth) = (0usize, 0usize);
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &b[i..];
        if rest.starts_with(b"<!--") {
            i = find(i + 4, b"-->");
        } else if rest.starts_with(b"<![CDATA[") {
            i = find(i + 9, b"]]>");
        } else if rest.starts_with(b"<?") {
            i = find(i + 2, b"?>");
        } else if rest.starts_with(b"<!") {
            // a declaration; its internal subset `[...]` may hold `>`
            let mut brackets = 0usize;
            i += 2;
            while i < b.len() {
                match b[i] {
                    b'[' => brackets += 1,
                    b']' => brackets = brackets.saturating_sub(1),
                    b'>' if brackets == 0 => break,
                    _ => {}
                }
                i += 1;
            }
            i += 1;
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = find(i + 2, b">");
        } else {
            // a start tag: to its `>`, skipping quoted attribute values
            let mut quote = None;
            let mut last = 0u8;
            i += 1;
            while i < b.len() {
                let c = b[i];
                match quote {
                    Some(q) if c == q => quote = None,
                    Some(_) => {}
                    None if c == b'"' || c == b'\'' => quote = Some(c),
                    None if c == b'>' => break,
                    None => {}
                }
                if !c.is_ascii_whitespace() {
                    last = c;
                }
                i += 1;
            }
            i += 1;
            if last != b'/' {
                depth += 1;
                if depth > MAX_URDF_DEPTH {
                    return Err(format!(
                        "elements nested more than {MAX_URDF_DEPTH} deep (a URDF needs about 5)"
                    ));
                }
            }
        }
    }
    Ok(())
}

/// One joint of the path and the direction it is walked in.
struct Step<'a> {
    joint: &'a urdf_rs::Joint,
    /// True when walked from child to parent.
    up: bool,
}

fn build(robot: &urdf_rs::Robot, src: &str, base_link: &str, tip_link: &str) -> Result<Chain> {
    let tree_err = |reason: String| RobotError::MalformedTree {
        source_name: src.to_owned(),
        reason,
    };
    // Links and the parent joint of every child link.
    let mut links: HashMap<&str, ()> = HashMap::new();
    for l in &robot.links {
        if links.insert(l.name.as_str(), ()).is_some() {
            return Err(tree_err(format!("link '{}' is declared twice", l.name)));
        }
    }
    let mut parent_joint: HashMap<&str, usize> = HashMap::new();
    for (k, j) in robot.joints.iter().enumerate() {
        for link in [&j.parent.link, &j.child.link] {
            if !links.contains_key(link.as_str()) {
                return Err(tree_err(format!(
                    "joint '{}' names the undeclared link '{}'",
                    j.name, link
                )));
            }
        }
        if let Some(&other) = parent_joint.get(j.child.link.as_str()) {
            return Err(tree_err(format!(
                "link '{}' is the child of two joints, '{}' and '{}'",
                j.child.link, robot.joints[other].name, j.name
            )));
        }
        parent_joint.insert(j.child.link.as_str(), k);
    }
    for link in [base_link, tip_link] {
        if !links.contains_key(link) {
            let mut known: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
            if known.len() > 20 {
                known.truncate(20);
                known.push("...");
            }
            return Err(RobotError::UnknownLink {
                source_name: src.to_owned(),
                link: link.to_owned(),
                known: known.join(", "),
            });
        }
    }
    // Ancestors (link, joint above it) from a link up to its root.
    let ancestors = |start: &str| -> Result<Vec<(String, Option<usize>)>> {
        let mut out = Vec::new();
        let mut link = start.to_owned();
        loop {
            if out.len() > robot.joints.len() {
                return Err(tree_err(format!(
                    "the parent relation has a cycle through link '{start}'"
                )));
            }
            match parent_joint.get(link.as_str()) {
                Some(&k) => {
                    out.push((link, Some(k)));
                    link = robot.joints[k].parent.link.clone();
                }
                None => {
                    out.push((link, None));
                    return Ok(out);
                }
            }
        }
    };
    let base_up = ancestors(base_link)?;
    let tip_up = ancestors(tip_link)?;
    // Deepest common ancestor: the first link above the tip that is also above the base.
    let Some((i_tip, i_base)) = tip_up
        .iter()
        .enumerate()
        .find_map(|(i, (l, _))| base_up.iter().position(|(b, _)| b == l).map(|j| (i, j)))
    else {
        return Err(RobotError::NoPath {
            source_name: src.to_owned(),
            base: base_link.to_owned(),
            tip: tip_link.to_owned(),
        });
    };
    let mut steps: Vec<Step> = Vec::new();
    for (_, k) in &base_up[..i_base] {
        if let Some(k) = k {
            steps.push(Step {
                joint: &robot.joints[*k],
                up: true,
            });
        }
    }
    for (_, k) in tip_up[..i_tip].iter().rev() {
        if let Some(k) = k {
            steps.push(Step {
                joint: &robot.joints[*k],
                up: false,
            });
        }
    }
    fold(steps, src, base_link, tip_link)
}

fn fold(steps: Vec<Step>, src: &str, base_link: &str, tip_link: &str) -> Result<Chain> {
    let mut chain = Chain {
        source_name: src.to_owned(),
        base_link: base_link.to_owned(),
        tip_link: tip_link.to_owned(),
        names: Vec::new(),
        types: Vec::new(),
        pre: Vec::new(),
        axes: Vec::new(),
        reversed: Vec::new(),
        last_m_tip: Isometry3::identity(),
        position_limits: Vec::new(),
        velocity_limits: Vec::new(),
        fast: Default::default(),
    };
    let invalid = |j: &urdf_rs::Joint, reason: String| RobotError::InvalidJoint {
        source_name: src.to_owned(),
        joint: j.name.clone(),
        reason,
    };
    let mut pending = Isometry3::identity();
    for Step { joint: j, up } in steps {
        let ty = match j.joint_type {
            urdf_rs::JointType::Fixed => None,
            urdf_rs::JointType::Revolute => Some(JointType::Revolute),
            urdf_rs::JointType::Continuous => Some(JointType::Continuous),
            urdf_rs::JointType::Prismatic => Some(JointType::Prismatic),
            ref other => {
                return Err(RobotError::UnsupportedJoint {
                    source_name: src.to_owned(),
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                });
            }
        };
        let (xyz, rpy) = (j.origin.xyz.0, j.origin.rpy.0);
        check_origin(xyz, rpy).map_err(|reason| invalid(j, reason))?;
        let origin = origin_to_isometry(xyz, rpy);
        let Some(ty) = ty else {
            // Fixed joint: fold its constant transform, never touch its axis.
            pending = if up {
                pending * origin.inverse()
            } else {
                pending * origin
            };
            continue;
        };
        if j.mimic.is_some() {
            return Err(RobotError::UnsupportedJoint {
                source_name: src.to_owned(),
                joint: j.name.clone(),
                kind: "mimic".to_owned(),
            });
        }
        let a = Vector3::from(j.axis.xyz.0);
        let norm = a.norm();
        if !norm.is_finite() || norm < 1e-12 {
            return Err(invalid(
                j,
                format!(
                    "the axis {:?} of a moving joint must be non-zero and finite",
                    a.as_slice()
                ),
            ));
        }
        let a = a / norm;
        if up {
            // child -> parent: (O J(q))^-1 = J(-q) O^-1.
            chain.pre.push(pending);
            chain.axes.push(-a);
            pending = origin.inverse();
        } else {
            chain.pre.push(pending * origin);
            chain.axes.push(a);
            pending = Isometry3::identity();
        }
        chain.reversed.push(up);
        chain.names.push(j.name.clone());
        chain.types.push(ty);
        let lim = &j.limit;
        chain.position_limits.push(match ty {
            JointType::Continuous => None,
            _ if lim.lower.is_nan() || lim.upper.is_nan() => {
                return Err(invalid(j, "NaN position limit".to_owned()));
            }
            _ if lim.lower > lim.upper => {
                return Err(invalid(
                    j,
                    format!("lower limit {} above upper limit {}", lim.lower, lim.upper),
                ));
            }
            // an absent <limit> (read as 0, 0) or URDF 1.2 omitted bounds (-inf, inf)
            _ if lim.lower == lim.upper
                || (lim.lower == f64::NEG_INFINITY && lim.upper == f64::INFINITY) =>
            {
                None
            }
            _ => Some((lim.lower, lim.upper)),
        });
        chain.velocity_limits.push(if lim.velocity > 0.0 {
            lim.velocity
        } else {
            f64::INFINITY
        });
    }
    chain.last_m_tip = pending;
    chain.fast = FastChain::compile(&chain.types, &chain.pre, &chain.axes, &chain.last_m_tip);
    Ok(chain)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    fn rx(a: f64) -> Matrix3<f64> {
        let (s, c) = a.sin_cos();
        Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
    }
    fn ry(a: f64) -> Matrix3<f64> {
        let (s, c) = a.sin_cos();
        Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
    }
    fn rz(a: f64) -> Matrix3<f64> {
        let (s, c) = a.sin_cos();
        Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    }

    /// R = Rz(yaw) Ry(pitch) Rx(roll), including pitch = pi/2 (the kinova trap);
    /// 1e-15: a few products of unit-size entries.
    #[test]
    fn rpy_convention() {
        for rpy in [
            [0.3, -0.2, 1.1],
            [std::f64::consts::PI, std::f64::consts::FRAC_PI_2, 0.0],
            [-1.0, 0.5, -2.5],
        ] {
            let r = rotation_from_rpy(rpy).to_rotation_matrix().into_inner();
            let expected = rz(rpy[2]) * ry(rpy[1]) * rx(rpy[0]);
            assert!((r - expected).norm() < 1e-15, "{rpy:?}");
        }
    }

    /// What opens a level and what does not: comments, CDATA, processing
    /// instructions, declarations with an internal subset, self-closing tags
    /// and quoted `>` or `/` in attribute values.
    #[test]
    fn depth_scan_follows_xml_lexing() {
        let deep = |n: usize, open: &str, close: &str| open.repeat(n) + &close.repeat(n);
        let ok = |s: &str| check_size_and_depth(s).is_ok();
        assert!(ok(&deep(64, "<a>", "</a>")));
        assert!(!ok(&deep(65, "<a>", "</a>")));
        assert!(!ok(&deep(65, "<a x='/'>", "</a>")));
        assert!(!ok(&deep(65, "<a x=\"/>\">", "</a>")));
        assert!(!ok(&deep(65, "<a\n>", "</a >")));
        assert!(ok(&"<a/>".repeat(1000)));
        assert!(ok(&"<a x='1' />".repeat(1000)));
        assert!(ok(&"<!-- <a> -->".repeat(1000)));
        assert!(ok(&"<![CDATA[ <a> ]]>".repeat(1000)));
        assert!(ok(&"<?pi <a> ?>".repeat(1000)));
        assert!(ok(&format!(
            "<!DOCTYPE r [ <!ENTITY e '<a>'> ]>{}",
            "<a/>".repeat(100)
        )));
        // unterminated constructs end the scan, the parser reports them
        assert!(ok("<!-- <a><a>"));
        assert!(ok("<a x='>"));
    }
}
