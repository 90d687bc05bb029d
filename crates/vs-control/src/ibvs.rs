//! The model of the law: configuration, task sequence and, per task, the
//! desired interaction matrix `L* = L(s*, Z*)` and its inverse, computed once.

use crate::config::{IbvsConfig, Inverse};
use crate::error::{ControlError, Result};
use crate::task::{StopRule, Task};
use nalgebra::{DMatrix, Matrix2x6, Matrix6};
use vs_geom::{DEFAULT_RCOND, ImageWindow, pinv, point_interaction, stack_point_interaction};

/// Below this many features the law with every weight 1 and `Lhat = L*`
/// reads the columns of `L*^+` (12 numbers per feature, stored padded to 16:
/// one vectorised pass, no 6 x 6 product); from this many, it sums `L*^T e`
/// from `s*` and `1/Z*` (3 numbers per feature) and applies
/// `P = (L*^T L*)^+`, which reads 3 numbers per feature instead of 16.
pub(crate) const PINV_COLUMNS_BELOW: usize = 16;

/// What is precomputed for one task.
#[derive(Clone, Debug)]
pub(crate) struct TaskModel {
    pub(crate) task: Task,
    /// `L*_i = L(s*_i, Z*_i)`, eq (3), one 2 x 6 block per feature.
    pub(crate) l_star: Vec<Matrix2x6<f64>>,
    /// `L*_i^T L*_i`, for the normal equations of `Drop` and `Weight`.
    pub(crate) gram: Vec<Matrix6<f64>>,
    /// `s*` and `1/Z*` as separate arrays, for
    /// `crate::sums::interaction_error_sums`.
    pub(crate) x_star: Vec<f64>,
    pub(crate) y_star: Vec<f64>,
    pub(crate) inv_z_star: Vec<f64>,
    /// `P = (L*^T L*)^+` (rank and threshold of the SVD of `L*`) or, for
    /// damped least squares, `(L*^T L* + mu^2 I)^-1`: the law with every
    /// feature at weight 1 is `P L*^T e`, which equals `L*^+ e` (resp. the
    /// damped `(L*^T L* + mu^2 I)^-1 L*^T e`) exactly, since
    /// `L^+ = (L^T L)^+ L^T`. Formed as `A^+ (A^+)^T` from the SVD's `A^+`
    /// (`A = L*`, resp. `[L*; mu I]`), whose product is `(A^T A)^+`.
    pub(crate) p: Matrix6<f64>,
    /// For fewer than [`PINV_COLUMNS_BELOW`] features: per feature `i`, the
    /// columns `2i` and `2i + 1` of `L*^+` (resp. of the damped inverse), as
    /// `crate::sums::column_pairs_error_product` reads them (entries 0..6 the
    /// column of `e_ix`, 8..14 that of `e_iy`, zero padding); the law is then
    /// `sum_i K_i e_i` in one vectorised pass (empty otherwise).
    pub(crate) pinv_columns: Vec<[f64; 16]>,
    /// Numerical rank of `L*` found by the SVD.
    pub(crate) rank: usize,
}

impl TaskModel {
    fn new(task: Task, inverse: &Inverse) -> Result<Self> {
        let n = task.len();
        let l_star: Vec<Matrix2x6<f64>> = task
            .s_star
            .iter()
            .zip(&task.z_star)
            .map(|(s, &z)| point_interaction(s, z))
            .collect();
        let gram = l_star.iter().map(|l| l.transpose() * l).collect();
        let (inv, rank) = match *inverse {
            Inverse::Pinv { rcond } => {
                let mut l = DMatrix::zeros(2 * n, 6);
                stack_point_interaction(&task.s_star, &task.z_star, &mut l)?;
                pinv(&l, rcond)?
            }
            Inverse::Dls { mu } => {
                // (L^T L + mu^2 I)^-1 L^T is the first 2N columns of [L; mu I]^+,
                // whose singular values are all >= mu (full column rank).
                let mut a = DMatrix::zeros(2 * n + 6, 6);
                for (i, l) in l_star.iter().enumerate() {
                    a.fixed_view_mut::<2, 6>(2 * i, 0).copy_from(l);
                }
                for k in 0..6 {
                    a[(2 * n + k, k)] = mu;
                }
                pinv(&a, DEFAULT_RCOND)?
            }
        };
        let pinv_columns = if n < PINV_COLUMNS_BELOW {
            (0..n)
                .map(|i| {
                    core::array::from_fn(|k| {
                        let (half, r) = (k / 8, k % 8);
                        if r < 6 { inv[(r, 2 * i + half)] } else { 0.0 }
                    })
                })
                .collect()
        } else {
            Vec::new()
        };
        let p = &inv * inv.transpose();
        let p = Matrix6::from_fn(|r, c| 0.5 * (p[(r, c)] + p[(c, r)]));
        Ok(Self {
            x_star: task.s_star.iter().map(|s| s.x).collect(),
            y_star: task.s_star.iter().map(|s| s.y).collect(),
            inv_z_star: task.z_star.iter().map(|z| 1.0 / z).collect(),
            task,
            l_star,
            gram,
            p,
            pinv_columns,
            rank,
        })
    }
}

/// The image-based visual servoing law (14)(15) and its task sequence: the
/// model half of a model/data pair (the workspace is [`crate::IbvsData`]).
///
/// Built once from an [`IbvsConfig`], the tasks and the [`StopRule`] rule;
/// immutable afterwards. [`Ibvs::control`] computes a frame's twist (eye-in-hand
/// or eye-to-hand, see [`crate::Mount`]) into an [`crate::IbvsData`] without
/// allocating.
///
/// ```
/// use nalgebra::Point3;
/// use vs_control::{Ibvs, IbvsConfig, IbvsData, StopRule, Task};
/// use vs_geom::Pose;
/// # fn main() -> Result<(), vs_control::ControlError> {
/// let o_points = [
///     Point3::new(-0.05, -0.05, 0.0), Point3::new(0.05, -0.05, 0.0),
///     Point3::new(0.05, 0.05, 0.0), Point3::new(-0.05, 0.05, 0.0),
/// ];
/// let task = Task::from_pose(&Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0])?, &o_points)?;
/// let ibvs = Ibvs::new(IbvsConfig::default(), vec![task], StopRule::default())?;
/// assert_eq!(ibvs.n_features(), 4);
/// assert_eq!(ibvs.desired_rank(0), Some(6));
/// # Ok(()) }
/// ```
#[derive(Clone, Debug)]
pub struct Ibvs {
    pub(crate) config: IbvsConfig,
    pub(crate) stop: StopRule,
    pub(crate) tasks: Vec<TaskModel>,
    pub(crate) n: usize,
    pub(crate) window: ImageWindow,
}

impl Ibvs {
    /// Checks the configuration, the stop rule and every task (same
    /// number of features in all, finite, depths above [`vs_geom::MIN_DEPTH`]),
    /// then computes each task's `L*` and its inverse (SVD, vs-geom's `pinv`,
    /// with the configured [`Inverse`]).
    pub fn new(config: IbvsConfig, tasks: Vec<Task>, stop: StopRule) -> Result<Ibvs> {
        config.validate()?;
        stop.validate()?;
        let Some(first) = tasks.first() else {
            return Err(ControlError::NoTasks);
        };
        let n = first.len();
        for (i, t) in tasks.iter().enumerate() {
            t.validate(i, n)?;
        }
        if n < config.min_points {
            return Err(ControlError::TooFewTaskFeatures {
                features: n,
                min_points: config.min_points,
            });
        }
        let window = config.window();
        let tasks = tasks
            .into_iter()
            .map(|t| TaskModel::new(t, &config.inverse))
            .collect::<Result<Vec<_>>>()?;
        Ok(Ibvs {
            config,
            stop,
            tasks,
            n,
            window,
        })
    }

    /// Number of features `N` of every task (the length of the per-frame inputs).
    pub fn n_features(&self) -> usize {
        self.n
    }

    /// Number of tasks in the sequence.
    pub fn n_tasks(&self) -> usize {
        self.tasks.len()
    }

    /// Task `index` of the sequence.
    pub fn task(&self, index: usize) -> Option<&Task> {
        self.tasks.get(index).map(|t| &t.task)
    }

    /// The configuration.
    pub fn config(&self) -> &IbvsConfig {
        &self.config
    }

    /// The stop rule (convergence, divergence, iteration limit).
    pub fn stop_rule(&self) -> &StopRule {
        &self.stop
    }

    /// The 2 x 6 block of `L* = L(s*, Z*)` (eq (3)) of feature `feature` of
    /// task `task`.
    pub fn desired_interaction(&self, task: usize, feature: usize) -> Option<&Matrix2x6<f64>> {
        self.tasks.get(task).and_then(|t| t.l_star.get(feature))
    }

    /// Numerical rank of task `task`'s `L*` (6 for a target that constrains
    /// the pose; fewer for 1 or 2 points or a degenerate configuration).
    pub fn desired_rank(&self, task: usize) -> Option<usize> {
        self.tasks.get(task).map(|t| t.rank)
    }
}
