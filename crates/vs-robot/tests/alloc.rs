//! The per-frame calls allocate nothing after construction (counting allocator).
// Test code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use vs_geom::{Pose, Twist};
use vs_robot::{BundledRobot, ChainData, EyeInHand, EyeToHand, JacobianFrame, RigData};

#[global_allocator]
static GLOBAL: vs_testkit::CountingAllocator = vs_testkit::CountingAllocator;

/// Allocations of this test's thread only are counted (`vs-testkit`).
#[test]
fn per_frame_calls_allocate_nothing() {
    for robot in [BundledRobot::Ur5, BundledRobot::Panda] {
        let chain = robot.chain().unwrap();
        let n = chain.dof();
        let e_m_c = Pose::from_vector6(&[0.0, 0.0, 0.05, 0.0, 0.0, 0.2]).unwrap();
        let b_m_c = Pose::from_vector6(&[1.0, 0.2, 0.8, 0.1, -1.2, 0.0]).unwrap();
        let eih = EyeInHand::new(chain.clone(), e_m_c);
        let e2h = EyeToHand::new(chain.clone(), b_m_c, e_m_c);
        let mut cd = ChainData::new(&chain);
        let mut rd = RigData::new(&chain);
        let mut q = vec![0.3; n];
        q[3] = -1.5;
        let mut q_dot = vec![0.0; n];
        let tw = Twist::new([0.01, -0.02, 0.03], [0.05, 0.1, -0.05]);
        let tracking = vs_testkit::track();
        let mut acc = 0.0;
        for frame in 0..1000 {
            q[0] = 0.3 + 1e-3 * frame as f64;
            q[4] = if frame % 100 == 0 { 0.0 } else { 0.3 }; // a singular wrist now and then
            acc += chain
                .forward_kinematics(&mut cd, &q)
                .unwrap()
                .translation()
                .x;
            chain.jacobian(&mut cd, &q, JacobianFrame::Base).unwrap();
            chain.jacobian(&mut cd, &q, JacobianFrame::Tip).unwrap();
            acc += chain.check_limits(&q).unwrap().violations as f64;
            let r = eih.joint_velocity(&mut rd, &q, &tw, &mut q_dot).unwrap();
            acc += r.scale;
            acc += eih.camera_twist(&mut rd, &q, &q_dot).unwrap().v.x;
            acc += eih.b_m_c(&mut rd, &q).unwrap().translation().y;
            e2h.joint_velocity(&mut rd, &q, &tw, &mut q_dot).unwrap();
            acc += e2h.camera_twist(&mut rd, &q, &q_dot).unwrap().w.z;
            acc += e2h.c_m_o(&mut rd, &q).unwrap().translation().z;
            acc += e2h.c_v_e(&mut rd, &q).unwrap().t.x;
        }
        let allocations = tracking.count();
        drop(tracking);
        assert!(acc.is_finite());
        assert_eq!(
            allocations, 0,
            "{robot:?}: {allocations} allocations in 1000 frames"
        );
    }
}
