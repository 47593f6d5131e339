//! The physical rig: table (and edge rails), the arm, one object placed in a
//! named pose with seeded jitter, and the rolling-resistance model.
//!
//! Thesis Sec. 6.1.1.3 and 6.1.2.1 describe the work surface (a wooden
//! laminate table; for the KUKA setup small rails at the edges keep balls on the
//! table), Sec. 7.4.1 the poses (flat, sideways, upright; long axis
//! perpendicular or parallel to the push).

use parry3d::utils::SdpMatrix3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::*;

use crate::arm::{Arm, ARM_USER_DATA};
use crate::catalogue::{Inertia, ObjectSpec, Primitive};
use crate::error::Result;
use crate::scene::{LongAxis, PoseSpec, Rest, Scene};

/// Smallest normal impulse (N·s per step) between arm and object that counts
/// as touching (1 µN·s: 0.24 mN at 240 Hz).
pub const TOUCH_IMPULSE: f32 = 1.0e-6;

/// What a collider is, for rendering and instance masks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// The table top.
    Table,
    /// An edge rail.
    Rail,
    /// A link of the arm (index into [`Arm::colliders`]).
    Arm(usize),
    /// Part `n` of the object.
    Object(usize),
}

impl Role {
    /// Whether the role never moves in a trial (the table and its rails):
    /// what the static layer of a trial's renders holds.
    pub fn is_static(&self) -> bool {
        matches!(self, Role::Table | Role::Rail)
    }
}

/// Instance id written into masks for each role (0 = nothing hit).
pub fn instance_id(role: Role) -> u8 {
    match role {
        Role::Table => 1,
        Role::Rail => 2,
        Role::Arm(_) => 3,
        Role::Object(_) => 4,
    }
}

/// The per-trial perturbation drawn from the seed (Sec. 7.4.1 trials vary
/// start pose; friction and mass vary between real objects and surfaces).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Jittered {
    /// Start position offset in x, y (m).
    pub offset: [f32; 2],
    /// Start yaw offset (rad).
    pub yaw: f32,
    /// Friction used (after jitter).
    pub friction: f32,
    /// Mass used (kg, after jitter).
    pub mass: f32,
}

impl Jittered {
    /// Draws the perturbation for `spec` from `seed` within the scene's bounds.
    /// The draws are made in a fixed order from a ChaCha8 stream, so a seed
    /// always gives the same trial.
    pub fn draw(scene: &Scene, spec: &ObjectSpec, seed: u64) -> Jittered {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let j = &scene.jitter;
        let mut sym = |b: f32| if b > 0.0 { rng.random_range(-b..=b) } else { 0.0 };
        let dx = sym(j.position);
        let dy = sym(j.position);
        let yaw = sym(j.yaw);
        let f = sym(j.friction);
        let m = sym(j.mass);
        Jittered {
            offset: [dx, dy],
            yaw,
            friction: spec.friction * (1.0 + f),
            mass: spec.mass * (1.0 + m),
        }
    }
}

/// The placed object.
#[derive(Clone, Debug)]
pub struct PlacedObject {
    /// Catalogue entry (unjittered).
    pub spec: ObjectSpec,
    /// The perturbation applied.
    pub jitter: Jittered,
    /// Its rigid body.
    pub body: RigidBodyHandle,
    /// Its colliders, one per part.
    pub colliders: Vec<ColliderHandle>,
}

/// Rotation placing an object in a named pose relative to a push heading.
///
/// The object's local bounding-box axes are sorted by extent: the shortest,
/// middle or longest one is made vertical for `flat`, `sideways` or `upright`;
/// of the two remaining axes the longer one is turned perpendicular or parallel
/// to `heading` (radians in the table plane).
pub fn pose_rotation(spec: &ObjectSpec, pose: PoseSpec, heading: f32) -> Rotation {
    let h = spec.half_extents();
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| h[a].total_cmp(&h[b]).then(a.cmp(&b)));
    let vertical = match pose.rest {
        Rest::Flat => idx[0],
        Rest::Sideways => idx[1],
        Rest::Upright => idx[2],
    };
    let rest: Vec<usize> = idx.iter().copied().filter(|&k| k != vertical).collect();
    let (long_h, other) = if h[rest[1]] >= h[rest[0]] {
        (rest[1], rest[0])
    } else {
        (rest[0], rest[1])
    };
    let d = Vector::new(heading.cos(), heading.sin(), 0.0);
    let long_dir = match pose.long_axis {
        LongAxis::Parallel => d,
        LongAxis::Perpendicular => Vector::new(-d.y, d.x, 0.0),
    };
    let mut cols = [Vector::ZERO; 3];
    cols[vertical] = Vector::Z;
    cols[long_h] = long_dir;
    cols[other] = Vector::Z.cross(long_dir);
    let mut m = rapier3d::glamx::Mat3::from_cols(cols[0], cols[1], cols[2]);
    if m.determinant() < 0.0 {
        cols[other] = -cols[other];
        m = rapier3d::glamx::Mat3::from_cols(cols[0], cols[1], cols[2]);
    }
    Rotation::from_mat3(&m).normalize()
}

/// Rolling-resistance torque impulse for one step (rapier 0.36 has no rolling
/// resistance of its own: Coulomb and twist friction at contacts, and a
/// viscous `angular_damping` of every rotation, but nothing opposing rolling).
///
/// Model: a body rolling on a horizontal support meets a resisting moment
/// `M = δ·N` (δ the rolling-resistance length, N the support's normal force)
/// opposing the horizontal component ω_h of its angular velocity — the
/// classical rolling-resistance couple from the forward shift of the normal
/// pressure in the deformed contact. The returned impulse `−δ·N·dt·ω̂_h` is
/// capped so that it can at most bring ω_h to zero in this step (a
/// resistance, never a drive). For a cylinder of radius r rolling without
/// slipping this gives the deceleration `a = g·δ / (r·(1 + I/(m r²)))`.
/// Equivalently a rolling-resistance force `F_r = c·N` with `c = δ/r`. δ is
/// the object's [`ObjectSpec::rolling_resistance`], from the cited
/// material pair of the catalogue ([`crate::catalogue::RollingPair`]).
pub fn rolling_resistance_impulse(
    delta: f32,
    normal_force: f32,
    angvel: Vector,
    inv_inertia: &SdpMatrix3<f32>,
    dt: f32,
) -> Vector {
    let wh = Vector::new(angvel.x, angvel.y, 0.0);
    let speed = wh.length();
    if delta <= 0.0 || normal_force <= 0.0 || speed < 1e-9 {
        return Vector::ZERO;
    }
    let dir = wh / speed;
    let mut j = delta * normal_force * dt;
    // Change of ω along dir per unit impulse.
    let k = dir.dot(*inv_inertia * dir);
    if k > 0.0 {
        j = j.min(speed / k);
    }
    -dir * j
}

/// The rapier world of one rig: table, rails, arm and (optionally) an object.
pub struct Rig {
    /// The physics world.
    pub world: PhysicsWorld,
    /// The arm.
    pub arm: Arm,
    /// The table-top collider.
    pub table: ColliderHandle,
    /// Edge-rail colliders.
    pub rails: Vec<ColliderHandle>,
    /// The object, if placed.
    pub object: Option<PlacedObject>,
    /// Scene table dimensions, for the "left the table" test.
    pub table_spec: crate::scene::Table,
    roles: std::collections::HashMap<ColliderHandle, Role>,
    support_force: f32,
}

impl Rig {
    /// Builds table, rails and arm of a scene (no object).
    pub fn new(scene: &Scene) -> Result<Rig> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, scene.physics.gravity);
        world.integration_parameters.dt = scene.physics.dt;
        world.integration_parameters.num_solver_iterations = scene.physics.solver_iterations;
        let t = &scene.table;
        let table_body =
            world
                .bodies
                .insert(RigidBodyBuilder::fixed().translation(Vector::new(t.centre[0], t.centre[1], 0.0)));
        let table = world.colliders.insert_with_parent(
            ColliderBuilder::cuboid(t.size[0] / 2.0, t.size[1] / 2.0, t.thickness / 2.0)
                .translation(Vector::new(0.0, 0.0, -t.thickness / 2.0))
                .friction(t.friction)
                .restitution(0.1),
            table_body,
            &mut world.bodies,
        );
        let mut roles = std::collections::HashMap::new();
        roles.insert(table, Role::Table);
        let mut rails = Vec::new();
        if let Some(r) = &t.rails {
            let (hx, hy) = (t.size[0] / 2.0, t.size[1] / 2.0);
            let w = r.width / 2.0;
            let z = r.height / 2.0;
            let pieces = [
                (Vector::new(hx - w, 0.0, z), Vector::new(w, hy, z)),
                (Vector::new(-hx + w, 0.0, z), Vector::new(w, hy, z)),
                (Vector::new(0.0, hy - w, z), Vector::new(hx - 2.0 * w, w, z)),
                (Vector::new(0.0, -hy + w, z), Vector::new(hx - 2.0 * w, w, z)),
            ];
            for (c, he) in pieces {
                let h = world.colliders.insert_with_parent(
                    ColliderBuilder::cuboid(he.x, he.y, he.z)
                        .translation(c)
                        .friction(t.friction)
                        .restitution(0.3),
                    table_body,
                    &mut world.bodies,
                );
                roles.insert(h, Role::Rail);
                rails.push(h);
            }
        }
        let arm = Arm::load(&scene.arm, &mut world)?;
        for (i, c) in arm.colliders.iter().enumerate() {
            roles.insert(c.handle, Role::Arm(i));
        }
        Ok(Rig {
            world,
            arm,
            table,
            rails,
            object: None,
            table_spec: scene.table.clone(),
            roles,
            support_force: 0.0,
        })
    }

    /// Places `spec` at the scene's start position in `pose` relative to the
    /// push heading (rad), perturbed by `jitter`; it rests on the table top.
    pub fn place_object(&mut self, scene: &Scene, spec: &ObjectSpec, pose: PoseSpec, heading: f32, jitter: Jittered) {
        let rot = Rotation::from_rotation_z(jitter.yaw) * pose_rotation(spec, pose, heading);
        let total_volume: f32 = spec.parts.iter().map(|p| p.primitive.volume()).sum();
        let density = jitter.mass / total_volume;
        let shapes: Vec<(Pose, SharedShape, f32)> = spec
            .parts
            .iter()
            .map(|p| {
                let off = Vector::from(p.offset);
                match p.primitive {
                    Primitive::Box { size } => (
                        Pose::from_translation(off),
                        SharedShape::cuboid(size[0] / 2.0, size[1] / 2.0, size[2] / 2.0),
                        0.0,
                    ),
                    // rapier cylinders run along local y; turn them onto z.
                    Primitive::Cylinder { radius, height } => (
                        Pose::from_parts(off, Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2)),
                        SharedShape::cylinder(height / 2.0, radius),
                        0.0,
                    ),
                    Primitive::Capsule { radius, height } => (
                        Pose::from_translation(off),
                        SharedShape::capsule_z(height / 2.0, radius),
                        0.0,
                    ),
                    Primitive::Sphere { radius } => (Pose::from_translation(off), SharedShape::ball(radius), radius),
                }
            })
            .collect();
        // Lowest point of the rotated object, to set it on the table.
        let mut zmin = f32::MAX;
        for (local, shape, _) in &shapes {
            let aabb = shape.compute_aabb(&(Pose::from_rotation(rot) * *local));
            zmin = zmin.min(aabb.mins.z);
        }
        let pos = Vector::new(
            scene.object_start[0] + jitter.offset[0],
            scene.object_start[1] + jitter.offset[1],
            -zmin + 2.0e-4,
        );
        let mut rb = RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(pos, rot))
            .can_sleep(false);
        let hollow = spec.inertia == Inertia::Hollow;
        if hollow {
            let r = shapes[0].2;
            let i = 2.0 / 3.0 * jitter.mass * r * r;
            rb = rb.additional_mass_properties(MassProperties::new(Vector::ZERO, jitter.mass, Vector::splat(i)));
        }
        let body = self.world.bodies.insert(rb);
        let mut colliders = Vec::new();
        for (k, (local, shape, _)) in shapes.into_iter().enumerate() {
            let c = ColliderBuilder::new(shape)
                .position(local)
                .density(if hollow { 0.0 } else { density })
                .friction(jitter.friction)
                .restitution(spec.restitution);
            let h = self.world.colliders.insert_with_parent(c, body, &mut self.world.bodies);
            self.roles.insert(h, Role::Object(k));
            colliders.push(h);
        }
        self.object = Some(PlacedObject {
            spec: spec.clone(),
            jitter,
            body,
            colliders,
        });
    }

    /// Role of a collider.
    pub fn role(&self, c: ColliderHandle) -> Option<Role> {
        self.roles.get(&c).copied()
    }

    /// All colliders with their roles, in a fixed order (table, rails, arm, object).
    pub fn colliders_with_roles(&self) -> Vec<(ColliderHandle, Role)> {
        let mut v = vec![(self.table, Role::Table)];
        v.extend(self.rails.iter().map(|&h| (h, Role::Rail)));
        v.extend(
            self.arm
                .colliders
                .iter()
                .enumerate()
                .map(|(i, c)| (c.handle, Role::Arm(i))),
        );
        if let Some(o) = &self.object {
            v.extend(o.colliders.iter().enumerate().map(|(k, &h)| (h, Role::Object(k))));
        }
        v
    }

    /// Pose of the object, if placed.
    pub fn object_pose(&self) -> Option<Pose> {
        self.object.as_ref().map(|o| *self.world.bodies[o.body].position())
    }

    /// Whether the arm is touching the object: some arm–object contact pair
    /// transmitted a normal impulse above [`TOUCH_IMPULSE`] in the last step.
    /// (Contact *points* are not used: rapier keeps predicted contacts several
    /// millimetres apart and recycles manifolds without refreshing distances.)
    pub fn arm_touches_object(&self) -> bool {
        let Some(o) = &self.object else { return false };
        o.colliders.iter().any(|&c| {
            self.world.narrow_phase.contact_pairs_with(c).any(|p| {
                let other = if p.collider1 == c { p.collider2 } else { p.collider1 };
                p.total_impulse_magnitude() > TOUCH_IMPULSE
                    && self
                        .world
                        .colliders
                        .get(other)
                        .and_then(|x| x.parent())
                        .and_then(|b| self.world.bodies.get(b))
                        .is_some_and(|b| b.user_data == ARM_USER_DATA)
            })
        })
    }

    /// Vertical support force on the object from the table and rails in the
    /// last step (N), from the solver's contact impulses.
    fn support_force_now(&self) -> f32 {
        let Some(o) = &self.object else { return 0.0 };
        let dt = self.world.integration_parameters.dt;
        let mut fz = 0.0;
        for &c in &o.colliders {
            for p in self.world.narrow_phase.contact_pairs_with(c) {
                let other = if p.collider1 == c { p.collider2 } else { p.collider1 };
                if matches!(self.role(other), Some(Role::Table | Role::Rail)) {
                    fz += p.total_impulse().z.abs();
                }
            }
        }
        fz / dt
    }

    /// Advances the world by one step, applying rolling resistance to the object
    /// from the support force of the previous step.
    pub fn step(&mut self) {
        if let Some(o) = &self.object {
            let delta = o.spec.rolling_resistance;
            if delta > 0.0 && self.support_force > 0.0 {
                let dt = self.world.integration_parameters.dt;
                let rb = &self.world.bodies[o.body];
                let imp = rolling_resistance_impulse(
                    delta,
                    self.support_force,
                    rb.angvel(),
                    &rb.mass_properties().effective_world_inv_inertia,
                    dt,
                );
                if let Some(rb) = self.world.bodies.get_mut(o.body) {
                    rb.apply_torque_impulse(imp, true);
                }
            }
        }
        self.world.step();
        self.support_force = self.support_force_now();
    }

    /// Whether the object has left the table: its centre is no longer over the
    /// top, or it has dropped below the top surface.
    pub fn object_left_table(&self) -> bool {
        match self.object_pose() {
            Some(p) => !self.table_spec.contains_xy(p.translation.x, p.translation.y) || p.translation.z < -0.01,
            None => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::tests::scene_path;

    #[test]
    fn poses_put_the_right_axis_up() {
        let s = Scene::load(scene_path("kuka")).unwrap();
        let b = s.object("biscuit_box").unwrap(); // 0.22 x 0.10 x 0.05
        let up = |pose: &str| {
            let r = pose_rotation(b, s.pose(pose).unwrap(), 0.0);
            let h = b.half_extents();
            // world z extent
            (0..3)
                .map(|k| {
                    (r * Vector::from(match k {
                        0 => [h[0], 0.0, 0.0],
                        1 => [0.0, h[1], 0.0],
                        _ => [0.0, 0.0, h[2]],
                    }))
                    .z
                    .abs()
                })
                .sum::<f32>()
        };
        assert!((up("flat_parallel") - 0.025).abs() < 1e-5);
        assert!((up("sideways_parallel") - 0.05).abs() < 1e-5);
        assert!((up("upright_perpendicular") - 0.11).abs() < 1e-5);
        // Long horizontal axis (0.22, local x) parallel to a push along +x for flat_parallel.
        let r = pose_rotation(b, s.pose("flat_parallel").unwrap(), 0.0);
        assert!((r * Vector::X).x.abs() > 0.999);
        let r = pose_rotation(b, s.pose("flat_perpendicular").unwrap(), 0.0);
        assert!((r * Vector::X).y.abs() > 0.999);
    }

    #[test]
    fn jitter_is_seeded_and_bounded() {
        let s = Scene::load(scene_path("katana")).unwrap();
        let o = s.object("book").unwrap();
        let a = Jittered::draw(&s, o, 7);
        assert_eq!(a, Jittered::draw(&s, o, 7));
        assert_ne!(a, Jittered::draw(&s, o, 8));
        for seed in 0..50 {
            let j = Jittered::draw(&s, o, seed);
            assert!(j.offset[0].abs() <= s.jitter.position && j.yaw.abs() <= s.jitter.yaw);
            assert!((j.mass / o.mass - 1.0).abs() <= s.jitter.mass + 1e-6);
            assert!((j.friction / o.friction - 1.0).abs() <= s.jitter.friction + 1e-6);
        }
    }

    #[test]
    fn rolling_resistance_opposes_and_never_reverses() {
        let inv = SdpMatrix3::new(10.0, 0.0, 0.0, 10.0, 0.0, 10.0);
        let w = Vector::new(2.0, 0.0, 5.0);
        let j = rolling_resistance_impulse(0.001, 3.0, w, &inv, 1.0 / 240.0);
        assert!(j.x < 0.0 && j.y == 0.0 && j.z == 0.0);
        assert!((j.x + 0.001 * 3.0 / 240.0).abs() < 1e-9);
        // Huge resistance: capped at stopping ω_h exactly.
        let j = rolling_resistance_impulse(1.0, 1e6, w, &inv, 1.0);
        assert!((w.x + 10.0 * j.x).abs() < 1e-5);
    }

    /// The rolling-resistance model against its closed form: a lying can set
    /// rolling at v0 stops after `v0² / (2a)`, `a = g·δ / (r·(1 + I/(m r²)))`
    /// = `g·δ / (1.5 r)` for a solid cylinder, δ the cited 2.03 mm.
    #[test]
    fn rolling_can_stops_where_the_resistance_says() {
        let s = Scene::load(scene_path("katana")).unwrap();
        let o = s.object("pepsi_can").unwrap();
        let mut j = Jittered::draw(&s, o, 0);
        j.offset = [0.0, 0.0];
        j.yaw = 0.0;
        let mut rig = Rig::new(&s).unwrap();
        // Axis along x: it rolls along +y.
        rig.place_object(
            &s,
            o,
            s.pose("flat_perpendicular").unwrap(),
            std::f32::consts::FRAC_PI_2,
            j,
        );
        for _ in 0..60 {
            rig.step();
        }
        let (r, v0) = (0.033f32, 0.1f32);
        let body = rig.object.as_ref().unwrap().body;
        let rb = rig.world.bodies.get_mut(body).unwrap();
        rb.set_linvel(Vector::new(0.0, v0, 0.0), true);
        rb.set_angvel(Vector::new(-v0 / r, 0.0, 0.0), true);
        let y0 = rig.object_pose().unwrap().translation.y;
        let mut steps = 0;
        while steps < 2400 {
            rig.step();
            steps += 1;
            let rb = &rig.world.bodies[body];
            if rb.linvel().length() < 1e-4 && steps > 10 {
                break;
            }
        }
        let travelled = rig.object_pose().unwrap().translation.y - y0;
        let a = -s.physics.gravity * o.rolling_resistance / (1.5 * r);
        let expect = v0 * v0 / (2.0 * a);
        eprintln!("can set rolling at {v0} m/s: rolled {travelled:.4} m, closed form {expect:.4} m");
        assert!(
            (travelled - expect).abs() < 0.15 * expect,
            "rolled {travelled} m, the model says {expect} m"
        );
    }

    #[test]
    fn objects_settle_on_the_table_in_every_pose() {
        let s = Scene::load(scene_path("katana")).unwrap();
        for name in ["book", "cleaning_wipes", "pepsi_can"] {
            for pose in ["flat_perpendicular", "upright_parallel"] {
                let mut rig = Rig::new(&s).unwrap();
                let o = s.object(name).unwrap();
                let j = Jittered::draw(&s, o, 1);
                rig.place_object(&s, o, s.pose(pose).unwrap(), std::f32::consts::FRAC_PI_2, j);
                let z0 = rig.object_pose().unwrap().translation.z;
                for _ in 0..60 {
                    rig.step();
                }
                let p = rig.object_pose().unwrap();
                assert!(
                    (p.translation.z - z0).abs() < 3e-3,
                    "{name} {pose}: {z0} -> {}",
                    p.translation.z
                );
                assert!(!rig.object_left_table());
            }
        }
    }
}
