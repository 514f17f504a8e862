#include "physics_bullet/robot_sim.h"

#ifndef BT_USE_DOUBLE_PRECISION
#error "sprawl-sim needs Bullet's double-precision build (BulletConfig-float64.cmake)"
#endif

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <random>

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btCollisionWorld.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <Eigen/Geometry>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "core/laws.h"
#include "core/scenario_io.h"
#include "physics_bullet/cvode_bdf.h"

namespace sprawl {
namespace {

constexpr double kDeg = M_PI / 180.0;
// Link layout: without the lateral hip flexure, hip link of leg i = link i, rod = link 6 + i;
// with it (extensions.lateral_hip_flexure), lateral link i = link i, hip link = 6 + i, rod = 12 + i
// (Featherstone needs every parent before its child). Impl::hip0/rod0/lat0 hold the offsets.
constexpr int kBase = -1;
// The lateral flexure's carrier link (extensions.lateral_hip_flexure): light against the 10 g leg
// it carries, so the joint's mode is the leg's; a massless link would make Featherstone singular.
constexpr double kLateralCarrierMass = 1e-4;     // [kg]
constexpr double kLateralCarrierInertia = 1e-9;  // [kg*m^2]
// Collision filter groups: spheres touch only the ground.
constexpr int kGroundGroup = 1, kSphereGroup = 2;

btVector3 bt(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d eig(const btVector3& v) { return {v.x(), v.y(), v.z()}; }
Vec3 arr(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

// Standard normal deviate from a 64-bit Mersenne twister (whose output the C++ standard fixes),
// by Box-Muller, so a seed gives the same perturbation on every platform.
double normal_deviate(std::mt19937_64& rng) {
  const double u1 = (static_cast<double>(rng() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  const double u2 = (static_cast<double>(rng() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

// The larger of roll and pitch of the body relative to the ground's own frame (the world
// rotated about y by the incline), so that standing on a slope is not counted as tilt [rad].
double tilt_from_ground(const Sample& smp, double incline) {
  const Eigen::Quaterniond body_to_world(smp.quat[0], smp.quat[1], smp.quat[2], smp.quat[3]);
  const Eigen::Quaterniond ground_to_world(Eigen::AngleAxisd(-incline, Eigen::Vector3d::UnitY()));
  const Eigen::Matrix3d R = (ground_to_world.conjugate() * body_to_world).toRotationMatrix();
  const double pitch = std::asin(std::clamp(R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  return std::max(std::abs(pitch), std::abs(roll));
}

// The sample cursor of a run, the same for every integrator: the next record index (at
// 1/record_rate) and the next strobe index (at each stride start).
struct SampleCursor {
  long next_sample = 0, next_strobe = 0;
};

// Files smp into the record and/or the strobe and checks the two end conditions every integrator
// applies after a sample: a non-finite state (`finite` false) and a tilt from the ground past
// flip [rad] (incline [rad]). Returns false, with tr.status set, when the run ends here.
bool file_sample(Trajectory& tr, SampleCursor& c, const Sample& smp, bool record, bool strobe, bool finite,
                 double incline, double flip) {
  if (record) {
    tr.samples.push_back(smp);
    ++c.next_sample;
  }
  if (strobe) {
    tr.strobe.push_back(smp);
    ++c.next_strobe;
  }
  if (!finite) {
    tr.status = "nonfinite";
    return false;
  }
  if (tilt_from_ground(smp, incline) > flip) {
    tr.status = "flip";
    return false;
  }
  return true;
}

}  // namespace

struct RobotSim::Impl {
  RobotModel model;
  SimOptions options;
  const Scenario& s() const { return model.scenario; }

  std::unique_ptr<btMultiBody> mb;
  btAlignedObjectArray<btScalar> scratch_r;
  btAlignedObjectArray<btVector3> scratch_v;
  btAlignedObjectArray<btMatrix3x3> scratch_m;

  // Collision detection only: no dynamics world, no constraint solver.
  btDefaultCollisionConfiguration collision_config;
  btCollisionDispatcher dispatcher{&collision_config};
  btDbvtBroadphase broadphase;
  btCollisionWorld collision_world{&dispatcher, &broadphase, &collision_config};
  std::unique_ptr<btStaticPlaneShape> ground_shape;
  btCollisionObject ground;
  std::unique_ptr<btBoxShape> step_shape;  // the raised side of a step in the ground, if any
  btCollisionObject step;
  btSphereShape foot_shape{1.0}, corner_shape{1.0};
  std::array<btCollisionObject, kSpheres> spheres;

  Eigen::Vector3d gravity;        // world [m/s^2]
  Eigen::Vector3d ground_normal;  // unit, pointing out of the ground
  double t = 0;
  long n = 0;
  std::array<double, kLegs> pressure{};
  std::array<int, kLegs> valve{};               // commanded valve state
  double tether_vx = 0, tether_vy = 0;          // filtered velocity [m/s]
  double ext_tether_vx = 0, ext_tether_vy = 0;  // extensions.tether_drag's filter [m/s]
  int hip0 = 0, rod0 = kLegs, lat0 = -1;        // link offsets (see the layout above)
  int links = 2 * kLegs;
  std::array<StickSlipState, kSpheres> stick{};
  std::array<Vec3, kSpheres> contact_force{}, contact_point{};
  std::array<double, kSpheres> penetration{};
  // The heading's integrals since construction or the last set_state (Sample::heading_cum_*) [s]:
  // integrate() adds step n's cos yaw_n * dt, sin yaw_n * dt (yaw_n = base_yaw() at t_n, held over
  // [t_n, t_n + dt)); run_cvode() sets them from its quadratures. sample() reports them, so every
  // step path (simulate(), the disturbance trials, the stroboscopic map) sums them in one place.
  double heading_cum_cos = 0, heading_cum_sin = 0;
  double step_cos_yaw = 1, step_sin_yaw = 0;  // cos, sin of the last integrate()'s yaw_n (fore-aft forces)

  // Heading of the body x axis in the ground plane [rad], as Sample::yaw.
  double base_yaw() const {
    const btMatrix3x3 R(mb->getWorldToBaseRot().inverse());
    return std::atan2(R[1][0], R[0][0]);
  }

  // Linearly implicit treatment of the stiff force elements (simulation.integrator =
  // "linearly_implicit", docs/timestep.md "Integrators"). Each element acts along a row J of the
  // generalized velocity (a prismatic joint coordinate, or a world direction at a foot's contact
  // point), with scalar force f(y, r) in that direction, r = J v its rate [m/s], y its coordinate.
  // contact_forces() records each foot's contact geometry here.
  struct FootContact {
    bool active = false;
    Eigen::Vector3d point, normal, v;  // contact point, ground normal, material point velocity [m/s]
    double depth = 0, fn = 0, ramp = 0;
  };
  std::array<FootContact, kLegs> foot{};
  static constexpr int kMaxRows = 4 * kLegs;  // piston + normal + 2 tangential per leg
  static constexpr int kMaxDofs = 6 + 3 * kLegs;
  using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxRows, kMaxRows>;
  using RowVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxRows, 1>;
  std::array<std::array<double, kMaxDofs>, kMaxRows> row_j{}, row_y{};  // J, and M^-1 J^T
  std::array<int, kMaxRows> row_sphere{};           // foot whose contact force the row adds to, -1: a joint
  std::array<Eigen::Vector3d, kMaxRows> row_dir{};  // world direction of a contact row

  Impl(const RobotModel& m, const SimOptions& o)
      : model(m),
        options(o),
        foot_shape(m.scenario.contact.foot_radius),
        corner_shape(m.scenario.contact.corner_radius) {
    build_multibody();
    build_collision();
    place_initial_state();
  }

  void build_multibody() {
    const RobotModel& m = model;
    const bool lateral = s().extensions.lateral_hip_flexure.enabled;
    if (lateral) {
      lat0 = 0;
      hip0 = kLegs;
      rod0 = 2 * kLegs;
      links = 3 * kLegs;
    }
    mb = std::make_unique<btMultiBody>(links, m.base_mass, bt(m.base_inertia), options.fixed_base,
                                       /*canSleep=*/false);
    const Legs& l = s().legs;
    for (int i = 0; i < kLegs; ++i) {
      const LegModel& leg = m.legs[i];
      // Link frame: z along the leg pointing from the foot to the hip, y = the bending axis.
      const Eigen::Vector3d ez = -leg.dir, ey = leg.axis, ex = ey.cross(ez);
      Eigen::Matrix3d link_to_body;
      link_to_body << ex, ey, ez;
      const Eigen::Quaterniond body_to_link(link_to_body.transpose());
      const btQuaternion rot(body_to_link.x(), body_to_link.y(), body_to_link.z(), body_to_link.w());
      if (lateral) {
        // A light carrier at the hip (body-frame axes) turning about the lateral bending axis:
        // normal to the leg and to the fore-aft bending axis (roughly the body's x axis).
        const Eigen::Vector3d lat_axis = leg.dir.cross(leg.axis).normalized();
        mb->setupRevolute(lat0 + i, kLateralCarrierMass,
                          btVector3(kLateralCarrierInertia, kLateralCarrierInertia, kLateralCarrierInertia), kBase,
                          btQuaternion::getIdentity(), bt(lat_axis), bt(leg.hip - m.base_com), btVector3(0, 0, 0),
                          true);
        mb->setupRevolute(hip0 + i, m.link_mass, bt(m.link_inertia), lat0 + i, rot, btVector3(0, 1, 0),
                          btVector3(0, 0, 0), btVector3(0, 0, -l.com_distance), true);
      } else {
        mb->setupRevolute(hip0 + i, m.link_mass, bt(m.link_inertia), kBase, rot, btVector3(0, 1, 0),
                          bt(leg.hip - m.base_com), btVector3(0, 0, -l.com_distance), true);
      }
      mb->setupPrismatic(rod0 + i, m.rod_mass, bt(m.rod_inertia), hip0 + i, btQuaternion::getIdentity(),
                         btVector3(0, 0, -1), btVector3(0, 0, -(leg.length - l.com_distance)), btVector3(0, 0, 0),
                         true);
    }
    mb->finalizeMultiDof();
    // Bullet defaults that would corrupt this model (docs/bullet_notes.md, section 1):
    mb->setLinearDamping(0.0);  // 0.04 by default, on every link and the base
    mb->setAngularDamping(0.0);
    mb->setMaxCoordinateVelocity(1e12);  // generalized velocities are clamped to +-100 by default
    mb->setCanSleep(false);              // sleeping freezes the body below 0.05 (m/s)^2 after 2 s
    mb->setHasSelfCollision(false);
    mb->setUseGyroTerm(true);
  }

  void build_collision() {
    const double a = s().environment.ground.incline_deg * kDeg;
    ground_normal = Eigen::Vector3d(-std::sin(a), 0.0, std::cos(a));
    gravity = Eigen::Vector3d(0, 0, -s().environment.gravity);
    // A step: the plane is the lower level, a large static box the upper one.
    const Ground& g = s().environment.ground;
    const double low = std::min(0.0, g.step_height), high = std::max(0.0, g.step_height);
    ground_shape = std::make_unique<btStaticPlaneShape>(bt(ground_normal), low);
    ground.setCollisionShape(ground_shape.get());
    ground.setCollisionFlags(ground.getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
    ground.setUserIndex(-1);
    collision_world.addCollisionObject(&ground, kGroundGroup, kSphereGroup);
    if (g.step_height != 0.0) {
      constexpr double kHalf = 50.0;  // [m] half extent of the raised side's box
      step_shape = std::make_unique<btBoxShape>(btVector3(kHalf, kHalf, 0.5 * (high - low) + 0.5));
      const double cx = g.step_height > 0 ? g.step_x + kHalf : g.step_x - kHalf;
      step.setCollisionShape(step_shape.get());
      step.setWorldTransform(
          btTransform(btQuaternion::getIdentity(), btVector3(cx, 0, high - 0.5 * (high - low) - 0.5)));
      step.setCollisionFlags(step.getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
      step.setUserIndex(-1);
      collision_world.addCollisionObject(&step, kGroundGroup, kSphereGroup);
    }
    for (int k = 0; k < kSpheres; ++k) {
      spheres[k].setCollisionShape(k < kLegs ? static_cast<btCollisionShape*>(&foot_shape) : &corner_shape);
      spheres[k].setUserIndex(k);
      spheres[k].setActivationState(DISABLE_DEACTIVATION);
      if (options.contacts) collision_world.addCollisionObject(&spheres[k], kSphereGroup, kGroundGroup);
    }
    collision_world.setForceUpdateAllAabbs(false);
  }

  // Body aligned with the ground, lowest sphere `drop_height` above it, at rest.
  void place_initial_state() {
    const RobotModel& m = model;
    double lowest = 1e9;
    for (const LegModel& leg : m.legs)
      lowest = std::min(lowest, (leg.hip + leg.length * leg.dir).z() - s().contact.foot_radius);
    for (const Eigen::Vector3d& c : m.corners) lowest = std::min(lowest, c.z() - s().contact.corner_radius);
    const double a = s().environment.ground.incline_deg * kDeg;
    const Eigen::Quaterniond body_to_world(Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitY()));
    const Eigen::Vector3d origin = ground_normal * (s().simulation.drop_height - lowest);
    const Eigen::Vector3d com = origin + body_to_world * m.base_com;
    mb->setBasePos(bt(com));
    const Eigen::Quaterniond w2b = body_to_world.conjugate();
    mb->setWorldToBaseRot(btQuaternion(w2b.x(), w2b.y(), w2b.z(), w2b.w()));
    mb->setBaseVel(btVector3(0, 0, 0));
    mb->setBaseOmega(btVector3(0, 0, 0));
    // Hips at their equilibrium; rods at rest on the retracted stop under the preload.
    const Piston& pp = s().piston;
    const double rod_rest = -pp.preload / (pp.spring_k + pp.stop_stiffness);
    for (int i = 0; i < kLegs; ++i) {
      mb->setJointPos(hip0 + i, 0.0);
      mb->setJointPos(rod0 + i, rod_rest);
      if (lat0 >= 0) mb->setJointPos(lat0 + i, 0.0);
    }
    for (int i = 0; i < links; ++i) mb->setJointVel(i, 0.0);
    if (s().simulation.perturbation > 0.0 && !options.fixed_base) {
      std::mt19937_64 rng(static_cast<std::uint64_t>(s().simulation.seed) * 0x9E3779B97F4A7C15ULL + 1);
      mb->setBaseVel(btVector3(s().simulation.perturbation * normal_deviate(rng), 0, 0));
    }
  }

  Eigen::Vector3d sphere_centre(int k) const {
    if (k < kLegs) return eig(mb->localPosToWorld(rod0 + k, btVector3(0, 0, 0)));
    return eig(mb->localPosToWorld(kBase, bt(model.corners[k - kLegs] - model.base_com)));
  }

  // Force F at world point c on the base (k >= 6) or on foot k's rod, whose COM is at `com`.
  void apply_force(int k, const Eigen::Vector3d& c, const Eigen::Vector3d& com, const Eigen::Vector3d& F) {
    const btVector3 torque = bt((c - com).cross(F));
    if (k >= kLegs) {
      mb->addBaseForce(bt(F));
      mb->addBaseTorque(torque);
    } else {
      mb->addLinkForce(rod0 + k, bt(F));
      mb->addLinkTorque(rod0 + k, torque);
    }
  }

  void contact_forces() {
    for (FootContact& f : foot) f.active = false;
    penetration.fill(0.0);
    contact_force.fill(Vec3{0, 0, 0});
    contact_point.fill(Vec3{0, 0, 0});
    if (!options.contacts) return;
    std::array<Eigen::Vector3d, kSpheres> centre;
    for (int k = 0; k < kSpheres; ++k) {
      centre[k] = sphere_centre(k);
      spheres[k].getWorldTransform().setOrigin(bt(centre[k]));
    }
    collision_world.performDiscreteCollisionDetection();

    // Deepest point of each sphere-ground manifold (a sphere on a plane gives one point; keeping
    // only the deepest also guards against duplicate points on meshes and heightfields).
    std::array<Eigen::Vector3d, kSpheres> normal, point;
    for (int m = 0; m < dispatcher.getNumManifolds(); ++m) {
      btPersistentManifold* man = dispatcher.getManifoldByIndexInternal(m);
      const bool sphere_is_a = man->getBody0()->getUserIndex() >= 0;  // ground objects have index -1
      const int k = (sphere_is_a ? man->getBody0() : man->getBody1())->getUserIndex();
      for (int p = 0; p < man->getNumContacts(); ++p) {
        const btManifoldPoint& pt = man->getContactPoint(p);
        const double depth = -pt.getDistance();
        if (depth <= penetration[k]) continue;
        penetration[k] = depth;
        // m_normalWorldOnB points from B to A; we want it out of the ground, into the sphere.
        normal[k] = sphere_is_a ? eig(pt.m_normalWorldOnB) : -eig(pt.m_normalWorldOnB);
        point[k] = sphere_is_a ? eig(pt.getPositionWorldOnB()) : eig(pt.getPositionWorldOnA());
      }
      man->clearManifold();  // fresh points every step: no stale points of a rolling sphere
    }

    std::array<btVector3, 3 * kLegs + 1> omega, vel;  // link frames, at each COM; [0] = base
    bool have_velocities = false;
    const Contact& c = s().contact;
    const GroundComplianceExt& belt = s().extensions.ground_compliance;
    for (int k = 0; k < kSpheres; ++k) {
      if (penetration[k] <= 0.0) {
        stick[k].active = false;
        continue;
      }
      if (!have_velocities) {
        mb->compTreeLinkVelocities(omega.data(), vel.data());
        have_velocities = true;
      }
      const int link = k < kLegs ? rod0 + k : kBase;
      const Eigen::Vector3d com = link == kBase ? eig(mb->getBasePos()) : centre[k];  // foot sphere = rod COM
      const Eigen::Vector3d w = eig(mb->localDirToWorld(link, omega[link + 1]));
      const Eigen::Vector3d v_com = eig(mb->localDirToWorld(link, vel[link + 1]));
      const Eigen::Vector3d v = v_com + w.cross(point[k] - com);  // material point at the contact
      const Eigen::Vector3d& nrm = normal[k];
      const double depth_rate = -v.dot(nrm);
      const double fn = (belt.enabled && k < kLegs)
                            ? belt_contact_normal_force(penetration[k], depth_rate, c, belt.stiffness, belt.damping)
                            : contact_normal_force(penetration[k], depth_rate, c);
      const Eigen::Vector3d v_t = v - v.dot(nrm) * nrm;
      const double ramp = contact_ramp(penetration[k], c);
      const Eigen::Vector3d ft = c.friction.law == "stick_slip"
                                     ? stick_slip_friction(stick[k], point[k], v_t, nrm, fn, ramp, c.friction)
                                     : regularized_friction(v_t, fn, ramp, c.friction);
      const Eigen::Vector3d F = fn * nrm + ft;
      if (k < kLegs) foot[k] = {true, point[k], nrm, v, penetration[k], fn, ramp};
      apply_force(k, point[k], com, F);
      contact_force[k] = {F.x(), F.y(), F.z()};
      contact_point[k] = {point[k].x(), point[k].y(), point[k].z()};
    }
  }

  void gravity_forces() {
    mb->addBaseForce(bt(mb->getBaseMass() * gravity));
    for (int i = 0; i < mb->getNumLinks(); ++i) mb->addLinkForce(i, bt(mb->getLinkMass(i) * gravity));
  }

  void joint_forces() {
    const Extensions& x = s().extensions;
    for (int i = 0; i < kLegs; ++i) {
      const double qd = mb->getJointVel(hip0 + i);
      double tau = hip_torque(mb->getJointPos(hip0 + i), qd, s().hip);
      if (x.hip_tubing_drag.enabled) tau -= x.hip_tubing_drag.damping * qd;
      mb->addJointTorque(hip0 + i, tau);
      mb->addJointTorque(rod0 + i,
                         piston_force(mb->getJointPos(rod0 + i), mb->getJointVel(rod0 + i), pressure[i], s().piston));
      if (lat0 >= 0) {
        const LateralHipFlexureExt& f = x.lateral_hip_flexure;
        mb->addJointTorque(lat0 + i, -f.stiffness * mb->getJointPos(lat0 + i) - f.damping * mb->getJointVel(lat0 + i));
      }
    }
  }

  void tether_force() {
    if (options.fixed_base) return;
    const Tether& tt = s().tether;
    const TetherDragExt& xt = s().extensions.tether_drag;
    Eigen::Vector3d F = Eigen::Vector3d::Zero();
    if (tt.enabled) F += Eigen::Vector3d(-tt.c * tether_vx, -tt.c * tether_vy, 0.0);
    if (xt.enabled) F += Eigen::Vector3d(-xt.c * ext_tether_vx, -xt.c * ext_tether_vy, 0.0);
    if (!tt.enabled && !xt.enabled) return;
    const Eigen::Vector3d p = eig(mb->localPosToWorld(kBase, bt(model.tether_point - model.base_com)));
    mb->addBaseForce(bt(F));
    mb->addBaseTorque(bt((p - eig(mb->getBasePos())).cross(F)));
  }

  // Everything that acts during [t, t + dt), evaluated at the state at t.
  void compute_forces() {
    for (int i = 0; i < kLegs; ++i) valve[i] = valve_open(t, model.legs[i].tripod, s().gait) ? 1 : 0;
    apply_forces();
  }
  // Every force law at the current state (the valve command does not enter them: it drives the
  // pressures through integrate() or the ODE's right-hand side).
  void apply_forces() {
    contact_forces();
    gravity_forces();
    joint_forces();
    tether_force();
  }

  // Foot normal force (paper eq. 3, or the ground_compliance belt in series) [N] at depth [m] and
  // depth rate [m/s], as contact_forces() applies it.
  double normal_law(double depth, double depth_rate) const {
    const Contact& c = s().contact;
    const GroundComplianceExt& belt = s().extensions.ground_compliance;
    return belt.enabled ? belt_contact_normal_force(depth, depth_rate, c, belt.stiffness, belt.damping)
                        : contact_normal_force(depth, depth_rate, c);
  }

  // After the explicit velocity update v_e = v_0 + dt M^-1 F(x_0, v_0) of the articulated-body
  // algorithm, the linearly implicit correction: every stiff row i has force f_i(y, r) with slopes
  // D = df/dr, K = df/dy (matrices over the rows: diagonal for the piston and normal rows, a 2 x 2
  // block per foot's friction and the friction's dependence on its foot's normal row), and the row forces at the end of
  // the step are linearized,
  //   f(y_1, r_1) = f_0 + D (r_1 - r_0) + K dt r_1,   r = J v, y_1 = y_0 + dt r_1
  // (linearly implicit Euler: backward Euler with one Newton step). The extra force dl = f_1 - f_0
  // changes the velocity by dt M^-1 J^T dl, so with W = J M^-1 J^T (Bullet's
  // calcAccelerationDeltasMultiDof on each row, on the articulated inertias of this step's ABA)
  // and A = -(D + dt K):
  //   (I + dt A W) dl = -A J (v_e - v_0) + dt K r_0.
  // The explicit part and the correction together are the force that acts over the step; it is
  // what contact_force reports.
  // `contact_rows` false: only the six piston rows (simulation.integrator =
  // "linearly_implicit_pistons"); the foot normal and friction stay explicit.
  void implicit_correction(double dt, const std::array<double, kMaxDofs>& v0, bool contact_rows) {
    const int nv = 6 + mb->getNumDofs();
    const btScalar* v = mb->getVelocityVector();
    int m = 0;
    RowMat D = RowMat::Zero(kMaxRows, kMaxRows), K = RowMat::Zero(kMaxRows, kMaxRows);
    const auto zero_row = [&](int i) { std::fill(row_j[i].begin(), row_j[i].begin() + nv, 0.0); };
    // Pistons: f = pressure force - preload - spring_k x - damping xdot + hard stop (core/laws.cpp
    // piston_force), along the prismatic joint. Slopes from the law's terms [N*s/m], [N/m].
    const Piston& pp = s().piston;
    for (int i = 0; i < kLegs; ++i) {
      const int link = rod0 + i;
      const double x = mb->getJointPos(link), xd = mb->getJointVel(link);
      zero_row(m);
      row_j[m][6 + mb->getLink(link).m_dofOffset] = 1.0;
      row_sphere[m] = -1;
      double d = -pp.damping, k = -pp.spring_k;
      if (hard_stop_force(x, xd, pp) != 0.0) {  // in a stop and pushing (the stop only pushes)
        d -= pp.stop_damping;
        k -= pp.stop_stiffness;
      }
      D(m, m) = d;
      K(m, m) = k;
      ++m;
    }
    const Friction& fr = s().contact.friction;
    const bool regularized = fr.law == "regularized";
    for (int k = 0; k < kLegs && contact_rows; ++k) {
      const FootContact& f = foot[k];
      if (!f.active) continue;
      // Normal row along the ground normal: r = v.n = -depth rate, y = -depth, so
      // D = -df/d(depth rate), K = -df/d(depth); one-sided differences of the law itself
      // (exact where it is linear in the rate, eq. 3), zero where the law clamps f at 0.
      const double rate = -f.v.dot(f.normal);
      const double f0 = normal_law(f.depth, rate);
      int normal_row = -1;
      if (f0 > 0.0) {
        normal_row = m;
        const double hr = 1e-6;                            // [m/s]
        const double hx = 1e-6 * std::max(f.depth, 1e-6);  // [m]
        zero_row(m);
        mb->fillContactJacobianMultiDof(rod0 + k, bt(f.point), bt(f.normal), row_j[m].data(), scratch_r, scratch_v,
                                        scratch_m);
        row_sphere[m] = k;
        row_dir[m] = f.normal;
        D(m, m) = std::min(0.0, -(normal_law(f.depth, rate + hr) - f0) / hr);
        K(m, m) = std::min(0.0, -(normal_law(f.depth + hx, rate) - f0) / hx);
        ++m;
      }
      // Regularized friction (core/laws.cpp regularized_friction): the 2 x 2 slope of the
      // tangential force in the slip velocity, by differences of the law at the same normal force
      // [N*s/m]. Below v_s (the viscous branch) it is a damper in both directions; above, a damper
      // of mu F_n / |v| across the slip and a negative slope along it where mu falls to mu_d. Only
      // the dissipative part is implicit: the symmetric slope with its positive eigenvalues
      // (energy sources) set to 0.
      if (!regularized || f.fn <= 0.0) continue;
      const Eigen::Vector3d vt = f.v - f.v.dot(f.normal) * f.normal;
      Eigen::Vector3d e1 = f.normal.cross(Eigen::Vector3d::UnitX());
      if (e1.norm() < 0.5) e1 = f.normal.cross(Eigen::Vector3d::UnitY());
      e1.normalize();
      const Eigen::Vector3d e2 = f.normal.cross(e1);
      const Eigen::Vector3d ft0 = regularized_friction(vt, f.fn, f.ramp, fr);
      const double h = 1e-6 * fr.v_s;  // [m/s]
      const Eigen::Vector3d g1 = (regularized_friction(vt + h * e1, f.fn, f.ramp, fr) - ft0) / h;
      const Eigen::Vector3d g2 = (regularized_friction(vt + h * e2, f.fn, f.ramp, fr) - ft0) / h;
      for (int a = 0; a < 2; ++a) {
        const Eigen::Vector3d& e = a == 0 ? e1 : e2;
        zero_row(m + a);
        mb->fillContactJacobianMultiDof(rod0 + k, bt(f.point), bt(e), row_j[m + a].data(), scratch_r, scratch_v,
                                        scratch_m);
        row_sphere[m + a] = k;
        row_dir[m + a] = e;
      }
      Eigen::Matrix2d G;
      G << e1.dot(g1), e1.dot(g2), e2.dot(g1), e2.dot(g2);
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig2(0.5 * (G + G.transpose()));
      const Eigen::Vector2d lambda = eig2.eigenvalues().cwiseMin(0.0);
      D.block<2, 2>(m, m) = eig2.eigenvectors() * lambda.asDiagonal() * eig2.eigenvectors().transpose();
      // The friction force is proportional to the normal force (f_t = mu(v) f_n ...), so it follows
      // the normal row's implicit change: d f_t / d(normal row) = (f_t / f_n) d f_n / d(normal row).
      if (normal_row >= 0)
        for (int a = 0; a < 2; ++a) {
          const double ratio = (a == 0 ? e1 : e2).dot(ft0) / f.fn;
          D(m + a, normal_row) = ratio * D(normal_row, normal_row);
          K(m + a, normal_row) = ratio * K(normal_row, normal_row);
        }
      m += 2;
    }
    if (m == 0) return;
    RowMat W(m, m);
    RowVec u_e(m), r0(m);
    for (int i = 0; i < m; ++i) {
      mb->calcAccelerationDeltasMultiDof(row_j[i].data(), row_y[i].data(), scratch_r, scratch_v);
      double ue = 0, r = 0;
      for (int q = 0; q < nv; ++q) {
        ue += row_j[i][q] * (v[q] - v0[q]);
        r += row_j[i][q] * v0[q];
      }
      u_e(i) = ue;
      r0(i) = r;
    }
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j) {
        double w = 0;
        for (int q = 0; q < nv; ++q) w += row_j[i][q] * row_y[j][q];
        W(i, j) = w;
      }
    const RowMat A = -(D.topLeftCorner(m, m) + dt * K.topLeftCorner(m, m));
    const RowMat S = RowMat::Identity(m, m) + dt * A * W;
    const RowVec rhs = -A * u_e + dt * K.topLeftCorner(m, m) * r0;
    const RowVec dl = S.partialPivLu().solve(rhs);
    std::array<double, kMaxDofs> dv{};
    for (int j = 0; j < m; ++j)
      for (int q = 0; q < nv; ++q) dv[q] += dt * row_y[j][q] * dl(j);
    mb->applyDeltaVeeMultiDof(dv.data(), 1.0);
    for (int j = 0; j < m; ++j) {
      if (row_sphere[j] < 0) continue;
      Vec3& F = contact_force[row_sphere[j]];
      for (int a = 0; a < 3; ++a) F[a] += dl(j) * row_dir[j][a];
    }
  }

  void integrate() {
    const double dt = s().simulation.dt;
    const std::string& integrator = s().simulation.integrator;
    if (integrator == "cvode_bdf")
      throw InputError("design", "simulation.integrator",
                       "cvode_bdf integrates whole runs (sprawl simulate, doe, ...); the fixed-step stepping of the "
                       "stroboscopic map and the disturbance trials needs \"explicit\" or a linearly implicit step");
    const bool implicit = integrator != "explicit";
    const double yaw = base_yaw();
    step_cos_yaw = std::cos(yaw);
    step_sin_yaw = std::sin(yaw);
    std::array<double, kMaxDofs> v0{};
    if (implicit) std::copy(mb->getVelocityVector(), mb->getVelocityVector() + 6 + mb->getNumDofs(), v0.begin());
    mb->computeAccelerationsArticulatedBodyAlgorithmMultiDof(dt, scratch_r, scratch_v, scratch_m, false, false, false);
    if (implicit) implicit_correction(dt, v0, integrator == "linearly_implicit");
    mb->stepPositionsMultiDof(dt);
    mb->clearForcesAndTorques();
    const Extensions& x = s().extensions;
    const double p_max = s().pneumatics.p_max, tau = s().pneumatics.tau;
    const double tau_vent = x.pressure_asymmetry.enabled ? x.pressure_asymmetry.vent_ratio * tau : tau;
    for (int i = 0; i < kLegs; ++i) {
      // The valve state that drives the pressure: the command; with valve_delay, the supply
      // reaches the piston `delay` after the valve opens (the rise is late, the vent is not: a
      // delay of both edges alike would only shift the whole periodic gait in time).
      bool drive = valve[i] != 0;
      if (x.valve_delay.enabled) {
        const double td = t - x.valve_delay.delay;
        drive = drive && td >= 0.0 && valve_open(td, model.legs[i].tripod, s().gait);
      }
      pressure[i] = pressure_step(pressure[i], drive ? p_max : 0.0, dt, drive ? tau : tau_vent);
    }
    const btVector3 v = mb->getBaseVel();
    tether_vx = low_pass_step(tether_vx, v.x(), dt, s().tether.filter_tau);
    tether_vy = low_pass_step(tether_vy, v.y(), dt, s().tether.filter_tau);
    if (x.tether_drag.enabled) {
      ext_tether_vx = low_pass_step(ext_tether_vx, v.x(), dt, x.tether_drag.filter_tau);
      ext_tether_vy = low_pass_step(ext_tether_vy, v.y(), dt, x.tether_drag.filter_tau);
    }
    heading_cum_cos += step_cos_yaw * dt;
    heading_cum_sin += step_sin_yaw * dt;
    ++n;
    t = n * dt;
  }

  // ---- simulation.integrator = "cvode_bdf" (docs/timestep.md, "Integrators") ----
  // The first-order ODE y' = f(t, y) of the whole model, integrated by CVODE's BDF. y, SI units:
  //   base COM position, world [m] (3); body->world quaternion (w, x, y, z) (4); joint positions,
  //   Bullet's link order [rad or m] (links); base angular velocity and COM velocity, world [rad/s,
  //   m/s] (6); joint rates (links); piston pressures [Pa] (6); the tether's and
  //   extensions.tether_drag's velocity filters [m/s] (4) -- the `coupled` states f depends on --
  //   then quadratures, which f does not read: per foot sum fx dt, sum max(fx, 0) dt, sum min(fx,
  //   0) dt, sum fx dt while the valve is shut [N*s] (4 x 6), the front corners' |F_z| dt [N*s],
  //   and cos yaw dt, sin yaw dt [s] (2).
  // The valve command is piecewise constant in time: CVODE stops at each of its edges and restarts
  // there (f jumps), with the command of the segment in between (seg_valve, seg_drive).
  struct OdeLayout {
    int q = 7, omega = 0, vel = 0, qd = 0, pressure = 0, filter = 0, coupled = 0;
    int cum_x = 0, cum_prop = 0, cum_brake = 0, cum_swing = 0, front = 0, heading = 0, n = 0;
  };
  OdeLayout lay;
  std::array<int, kLegs> seg_valve{}, seg_drive{};  // valve command; whether the supply drives the pressure

  void make_layout() {
    lay.omega = lay.q + links;
    lay.vel = lay.omega + 3;
    lay.qd = lay.vel + 3;
    lay.pressure = lay.qd + links;
    lay.filter = lay.pressure + kLegs;
    lay.coupled = lay.filter + 4;
    lay.cum_x = lay.coupled;
    lay.cum_prop = lay.cum_x + kLegs;
    lay.cum_brake = lay.cum_prop + kLegs;
    lay.cum_swing = lay.cum_brake + kLegs;
    lay.front = lay.cum_swing + kLegs;
    lay.heading = lay.front + 1;  // integrals of cos yaw, sin yaw (Sample::heading_cum_*)
    lay.n = lay.heading + 2;
  }

  void get_ode_state(double* y) const {
    const btVector3 p = mb->getBasePos(), w = mb->getBaseOmega(), v = mb->getBaseVel();
    const btQuaternion b2w = mb->getWorldToBaseRot().inverse();
    const double head[7] = {p.x(), p.y(), p.z(), b2w.w(), b2w.x(), b2w.y(), b2w.z()};
    std::copy(head, head + 7, y);
    for (int i = 0; i < links; ++i) {
      y[lay.q + i] = mb->getJointPos(i);
      y[lay.qd + i] = mb->getJointVel(i);
    }
    for (int a = 0; a < 3; ++a) {
      y[lay.omega + a] = w[a];
      y[lay.vel + a] = v[a];
    }
    for (int i = 0; i < kLegs; ++i) y[lay.pressure + i] = pressure[i];
    const double f[4] = {tether_vx, tether_vy, ext_tether_vx, ext_tether_vy};
    std::copy(f, f + 4, y + lay.filter);
  }

  // The multibody and the model's own states from y; the quaternion normalized (the dynamics see
  // a rotation; its norm is CVODE's to drift and ours to reset at each restart).
  void set_ode_state(const double* y) {
    mb->setBasePos(btVector3(y[0], y[1], y[2]));
    const double qn = std::sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5] + y[6] * y[6]);
    mb->setWorldToBaseRot(btQuaternion(y[4] / qn, y[5] / qn, y[6] / qn, y[3] / qn).inverse());
    for (int i = 0; i < links; ++i) {
      mb->setJointPos(i, y[lay.q + i]);
      mb->setJointVel(i, y[lay.qd + i]);
    }
    mb->setBaseOmega(btVector3(y[lay.omega], y[lay.omega + 1], y[lay.omega + 2]));
    mb->setBaseVel(btVector3(y[lay.vel], y[lay.vel + 1], y[lay.vel + 2]));
    for (int i = 0; i < kLegs; ++i) pressure[i] = y[lay.pressure + i];
    tether_vx = y[lay.filter];
    tether_vy = y[lay.filter + 1];
    ext_tether_vx = y[lay.filter + 2];
    ext_tether_vy = y[lay.filter + 3];
  }

  // f(t, y): the forces exactly as the explicit step evaluates them at its start, Bullet's
  // articulated-body algorithm for the accelerations, the pressure ODE (eq. 2) and the filters.
  bool ode_rhs(const double* y, double* ydot) {
    for (int i = 0; i < lay.coupled; ++i)
      if (!std::isfinite(y[i])) return false;
    set_ode_state(y);
    for (int i = 0; i < kLegs; ++i) valve[i] = seg_valve[i];
    apply_forces();
    // With dt = 0 the ABA leaves the velocities alone; its output (base angular and linear
    // acceleration in the world frame, then the joint accelerations) stays in scratch_r from index
    // getNumDofs() on (btMultiBody.cpp of Bullet 3.24; tests/physics_bullet/cvode_test.cpp checks
    // it against a velocity step).
    mb->computeAccelerationsArticulatedBodyAlgorithmMultiDof(0.0, scratch_r, scratch_v, scratch_m, false, false, false);
    const btScalar* acc = &scratch_r[mb->getNumDofs()];
    mb->clearForcesAndTorques();
    // Kinematics: x' = v; q' = (1/2) (0, omega) * q for the body->world quaternion, omega in world.
    const double w[3] = {y[lay.omega], y[lay.omega + 1], y[lay.omega + 2]};
    const double qw = y[3], qx = y[4], qy = y[5], qz = y[6];
    for (int a = 0; a < 3; ++a) ydot[a] = y[lay.vel + a];
    ydot[3] = -0.5 * (w[0] * qx + w[1] * qy + w[2] * qz);
    ydot[4] = 0.5 * (w[0] * qw + w[1] * qz - w[2] * qy);
    ydot[5] = 0.5 * (w[1] * qw + w[2] * qx - w[0] * qz);
    ydot[6] = 0.5 * (w[2] * qw + w[0] * qy - w[1] * qx);
    for (int a = 0; a < 6; ++a) ydot[lay.omega + a] = acc[a];  // omega then vel: adjacent in y and in acc
    for (int i = 0; i < links; ++i) {
      ydot[lay.q + i] = y[lay.qd + i];
      ydot[lay.qd + i] = acc[6 + mb->getLink(i).m_dofOffset];
    }
    // Paper eq. 2: tau dp/dt = p0 - p, p0 = p_max while the supply drives the piston.
    const Extensions& x = s().extensions;
    const double p_max = s().pneumatics.p_max, tau = s().pneumatics.tau;
    const double tau_vent = x.pressure_asymmetry.enabled ? x.pressure_asymmetry.vent_ratio * tau : tau;
    for (int i = 0; i < kLegs; ++i) {
      const bool drive = seg_drive[i] != 0;
      ydot[lay.pressure + i] = ((drive ? p_max : 0.0) - y[lay.pressure + i]) / (drive ? tau : tau_vent);
    }
    const double vx = y[lay.vel], vy = y[lay.vel + 1];
    ydot[lay.filter] = (vx - y[lay.filter]) / s().tether.filter_tau;
    ydot[lay.filter + 1] = (vy - y[lay.filter + 1]) / s().tether.filter_tau;
    const bool ext = x.tether_drag.enabled;
    ydot[lay.filter + 2] = ext ? (vx - y[lay.filter + 2]) / x.tether_drag.filter_tau : 0.0;
    ydot[lay.filter + 3] = ext ? (vy - y[lay.filter + 3]) / x.tether_drag.filter_tau : 0.0;
    // Quadratures of the ground reaction forces, as the explicit loop sums them (simulate()).
    const double yaw = base_yaw(), cy = std::cos(yaw), sy = std::sin(yaw);
    for (int leg = 0; leg < kLegs; ++leg) {
      const Vec3& F = contact_force[leg];
      const double fx = F[0] * cy + F[1] * sy;
      ydot[lay.cum_x + leg] = fx;
      ydot[lay.cum_prop + leg] = std::max(fx, 0.0);
      ydot[lay.cum_brake + leg] = std::min(fx, 0.0);
      ydot[lay.cum_swing + leg] = seg_valve[leg] == 0 ? fx : 0.0;
    }
    ydot[lay.front] = std::abs(contact_force[kFrontCorners[0]][2]) + std::abs(contact_force[kFrontCorners[1]][2]);
    ydot[lay.heading] = cy;
    ydot[lay.heading + 1] = sy;
    for (int i = 0; i < lay.n; ++i)
      if (!std::isfinite(ydot[i])) return false;
    return true;
  }

  // The first edge of the valve command (both tripods; with extensions.valve_delay also of the
  // delayed supply and its start at t = delay) after `after` [s]. Tripod 0 opens at k T and shuts at
  // (k + duty) T, tripod 1 half a period later (core/laws.cpp valve_open).
  double next_valve_edge(double after) const {
    const Gait& g = s().gait;
    const double T = g.stride_period, eps = 1e-9 * T;
    double best = HUGE_VAL;
    const auto edges_shifted_by = [&](double shift) {
      for (const double off : {0.0, 0.5})
        for (const double ph : {0.0, g.duty}) {
          double k = std::floor((after - shift) / T - off - ph);
          for (int j = 0; j < 3; ++j, k += 1.0) {
            const double te = (k + off + ph) * T + shift;
            if (te > after + eps) {
              best = std::min(best, te);
              break;
            }
          }
        }
    };
    edges_shifted_by(0.0);
    const ValveDelayExt& vd = s().extensions.valve_delay;
    if (vd.enabled) {
      edges_shifted_by(vd.delay);
      if (vd.delay > after + eps) best = std::min(best, vd.delay);
    }
    return best;
  }

  // The valve command of the segment (a, b) between two edges, read at its midpoint.
  void set_segment(double a, double b) {
    const double mid = 0.5 * (a + b);
    const ValveDelayExt& vd = s().extensions.valve_delay;
    for (int i = 0; i < kLegs; ++i) {
      const bool open = valve_open(mid, model.legs[i].tripod, s().gait);
      bool drive = open;
      if (vd.enabled)
        drive = drive && mid - vd.delay >= 0.0 && valve_open(mid - vd.delay, model.legs[i].tripod, s().gait);
      seg_valve[i] = open ? 1 : 0;
      seg_drive[i] = drive ? 1 : 0;
    }
  }

  // A whole run with CVODE, recorded as simulate() records the explicit one: a sample at each
  // 1/record_rate and a strobe sample at each stride start, CVODE integrating to each of those
  // times (CV_NORMAL). Forces, valve and penetration of a sample are evaluated at its state. The
  // impulses are the quadratures above (exact up to CVODE's error control); the stride's peak
  // foot F_z is the largest of the recorded samples' since the last stride start.
  void run_cvode(Trajectory& tr);

  Sample sample() const {
    Sample out;
    out.t = t;
    out.pos = arr(mb->getBasePos());
    const btQuaternion b2w = mb->getWorldToBaseRot().inverse();
    out.quat = {b2w.w(), b2w.x(), b2w.y(), b2w.z()};
    out.vel = arr(mb->getBaseVel());
    out.omega = arr(mb->getBaseOmega());
    const Eigen::Matrix3d R = Eigen::Quaterniond(b2w.w(), b2w.x(), b2w.y(), b2w.z()).toRotationMatrix();
    out.pitch = std::asin(std::clamp(R(2, 0), -1.0, 1.0));  // nose up: the body x axis points up
    out.roll = std::atan2(R(2, 1), R(2, 2));
    out.yaw = std::atan2(R(1, 0), R(0, 0));
    for (int i = 0; i < kLegs; ++i) {
      out.hip_q[i] = mb->getJointPos(hip0 + i);
      out.hip_qd[i] = mb->getJointVel(hip0 + i);
      out.piston_x[i] = mb->getJointPos(rod0 + i);
      out.piston_xd[i] = mb->getJointVel(rod0 + i);
      out.pressure[i] = pressure[i];
      out.valve[i] = valve[i];
    }
    out.contact_force = contact_force;
    out.contact_point = contact_point;
    out.penetration = penetration;
    out.heading_cum_cos = heading_cum_cos;
    out.heading_cum_sin = heading_cum_sin;
    return out;
  }

  bool finite() const {
    const btScalar* v = mb->getVelocityVector();
    for (int i = 0; i < 6 + mb->getNumDofs(); ++i)
      if (!std::isfinite(v[i])) return false;
    const btVector3 p = mb->getBasePos();
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) return false;
    for (int i = 0; i < mb->getNumLinks(); ++i)
      if (!std::isfinite(mb->getJointPos(i))) return false;
    return true;
  }

  double energy() const {
    std::array<btVector3, 3 * kLegs + 1> omega, vel;
    mb->compTreeLinkVelocities(omega.data(), vel.data());
    auto kinetic = [](double m, const btVector3& I, const btVector3& w, const btVector3& v) {
      return 0.5 * m * v.length2() + 0.5 * (I.x() * w.x() * w.x() + I.y() * w.y() * w.y() + I.z() * w.z() * w.z());
    };
    double E = options.fixed_base ? 0.0 : kinetic(mb->getBaseMass(), mb->getBaseInertia(), omega[0], vel[0]);
    E -= mb->getBaseMass() * gravity.dot(eig(mb->getBasePos()));
    for (int i = 0; i < mb->getNumLinks(); ++i) {
      E += kinetic(mb->getLinkMass(i), mb->getLinkInertia(i), omega[i + 1], vel[i + 1]);
      E -= mb->getLinkMass(i) * gravity.dot(eig(mb->localPosToWorld(i, btVector3(0, 0, 0))));
    }
    const Piston& pp = s().piston;
    for (int i = 0; i < kLegs; ++i) {
      const double q = mb->getJointPos(hip0 + i), x = mb->getJointPos(rod0 + i);
      E += 0.5 * s().hip.stiffness * q * q + pp.preload * x + 0.5 * pp.spring_k * x * x;
      if (lat0 >= 0) {
        const double ql = mb->getJointPos(lat0 + i);
        E += 0.5 * s().extensions.lateral_hip_flexure.stiffness * ql * ql;
      }
      const double over = x < 0 ? -x : (x > pp.stroke ? x - pp.stroke : 0.0);
      E += 0.5 * pp.stop_stiffness * over * over;
    }
    const Contact& c = s().contact;
    if (options.contacts)
      for (int k = 0; k < kSpheres; ++k) {
        const Eigen::Vector3d centre = sphere_centre(k);
        const double r = k < kLegs ? c.foot_radius : c.corner_radius;
        const double depth = r - centre.dot(ground_normal);
        if (depth > 0) E += c.k * std::pow(depth, c.n + 1.0) / (c.n + 1.0);
      }
    return E;
  }
};

void RobotSim::Impl::run_cvode(Trajectory& tr) {
  const Simulation& sim = s().simulation;
  if (s().contact.friction.law == "stick_slip")
    throw InputError("design", "contact.friction.law",
                     "the stick-slip law keeps an anchor state that jumps between sticking and slipping, which "
                     "simulation.integrator = cvode_bdf does not integrate: use \"regularized\" or another integrator");
  make_layout();
  std::vector<double> y(lay.n, 0.0), atol(lay.n, sim.atol);
  get_ode_state(y.data());
  // Absolute tolerances in the states' SI units, the pressures' per bar (1e5 Pa) so that one atol
  // means the same for them.
  constexpr double kPressureScale = 1e5;  // [Pa]
  for (int i = 0; i < kLegs; ++i) atol[lay.pressure + i] = sim.atol * kPressureScale;
  CvodeBdf ode(
      lay.n, lay.coupled, [this](double, const double* yy, double* yd) { return ode_rhs(yy, yd); }, sim.rtol, atol);

  const double T = s().gait.stride_period, eps = 1e-9 * T;
  const double flip = sim.flip_deg * kDeg;
  tr.grf_per_step = true;
  std::array<double, kLegs> peak_z;
  peak_z.fill(-HUGE_VAL);
  SampleCursor cur;
  double t_now = 0, seg_start = 0, seg_end = next_valve_edge(0.0);
  set_segment(seg_start, seg_end);
  ode.restart(0.0, y.data(), seg_end);
  const auto wall_start = std::chrono::steady_clock::now();
  const auto renormalize = [&y] {
    const double qn = std::sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5] + y[6] * y[6]);
    for (int a = 3; a < 7; ++a) y[a] /= qn;
  };
  bool failed = false;
  for (long outputs = 0;; ++outputs) {
    const double ts = static_cast<double>(cur.next_sample) / sim.record_rate;
    const double tb = static_cast<double>(cur.next_strobe) * T;
    double tout = std::min(ts, tb);
    if (tout > sim.duration + eps) break;
    const bool record = ts <= tout + eps, strobe = tb <= tout + eps;
    if (sim.max_wall_s > 0 && outputs % 200 == 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count() > sim.max_wall_s) {
      tr.status = "timeout";
      break;
    }
    // Across the valve edges before tout: stop at each, restart with the next segment's command.
    while (tout > seg_end + eps) {
      if (!ode.advance(seg_end, y.data())) {
        failed = true;
        break;
      }
      t_now = seg_end;
      renormalize();
      seg_start = seg_end;
      seg_end = next_valve_edge(seg_start);
      set_segment(seg_start, seg_end);
      ode.restart(seg_start, y.data(), seg_end);
    }
    if (failed) break;
    if (std::abs(tout - seg_end) <= eps) tout = seg_end;
    if (tout > t_now) {
      if (!ode.advance(tout, y.data())) {
        failed = true;
        break;
      }
      t_now = tout;
    }
    // The sample: the state at t_now, its forces and valve command as compute_forces() gives them.
    set_ode_state(y.data());
    t = t_now;
    compute_forces();
    mb->clearForcesAndTorques();
    heading_cum_cos = y[lay.heading];
    heading_cum_sin = y[lay.heading + 1];
    Sample smp = sample();
    for (int leg = 0; leg < kLegs; ++leg) {
      smp.grf_cum_x[leg] = y[lay.cum_x + leg];
      smp.grf_cum_prop[leg] = y[lay.cum_prop + leg];
      smp.grf_cum_brake[leg] = y[lay.cum_brake + leg];
      smp.grf_cum_swing[leg] = y[lay.cum_swing + leg];
    }
    smp.grf_peak_z = peak_z;
    smp.front_corner_cum_z = y[lay.front];
    if (!file_sample(tr, cur, smp, record, strobe, finite(), s().environment.ground.incline_deg * kDeg, flip)) break;
    if (strobe) peak_z.fill(-HUGE_VAL);
    for (int leg = 0; leg < kLegs; ++leg) peak_z[leg] = std::max(peak_z[leg], contact_force[leg][2]);
  }
  if (failed) tr.status = "integrator_failure";
  tr.end_time = t_now;
  tr.steps = ode.steps();
  tr.rhs_evals = ode.rhs_evals();
  tr.jac_evals = ode.jac_evals();
  tr.linear_setups = ode.linear_setups();
}

RobotSim::RobotSim(const RobotModel& model, const SimOptions& options)
    : impl_(std::make_unique<Impl>(model, options)) {}
RobotSim::~RobotSim() = default;

void RobotSim::step() {
  impl_->compute_forces();
  impl_->integrate();
}
double RobotSim::time() const { return impl_->t; }
long RobotSim::steps() const { return impl_->n; }
Sample RobotSim::sample() const { return impl_->sample(); }
bool RobotSim::finite() const { return impl_->finite(); }
double RobotSim::energy() const { return impl_->energy(); }
SimState RobotSim::state() const {
  const Impl& m = *impl_;
  SimState st;
  st.step = m.n;
  st.pos = arr(m.mb->getBasePos());
  const btQuaternion b2w = m.mb->getWorldToBaseRot().inverse();
  st.quat = {b2w.w(), b2w.x(), b2w.y(), b2w.z()};
  st.vel = arr(m.mb->getBaseVel());
  st.omega = arr(m.mb->getBaseOmega());
  for (int i = 0; i < kLegs; ++i) {
    st.q[i] = m.mb->getJointPos(m.hip0 + i);
    st.qd[i] = m.mb->getJointVel(m.hip0 + i);
    st.q[kLegs + i] = m.mb->getJointPos(m.rod0 + i);
    st.qd[kLegs + i] = m.mb->getJointVel(m.rod0 + i);
    if (m.lat0 >= 0) {
      st.lateral_q[i] = m.mb->getJointPos(m.lat0 + i);
      st.lateral_qd[i] = m.mb->getJointVel(m.lat0 + i);
    }
  }
  st.pressure = m.pressure;
  st.tether_vx = m.tether_vx;
  st.tether_vy = m.tether_vy;
  st.ext_tether_vx = m.ext_tether_vx;
  st.ext_tether_vy = m.ext_tether_vy;
  st.stick = m.stick;
  return st;
}

void RobotSim::set_state(const SimState& st) {
  Impl& m = *impl_;
  m.n = st.step;
  m.t = st.step * m.s().simulation.dt;
  m.mb->setBasePos(btVector3(st.pos[0], st.pos[1], st.pos[2]));
  m.mb->setWorldToBaseRot(btQuaternion(st.quat[1], st.quat[2], st.quat[3], st.quat[0]).inverse());
  m.mb->setBaseVel(btVector3(st.vel[0], st.vel[1], st.vel[2]));
  m.mb->setBaseOmega(btVector3(st.omega[0], st.omega[1], st.omega[2]));
  for (int i = 0; i < kLegs; ++i) {
    m.mb->setJointPos(m.hip0 + i, st.q[i]);
    m.mb->setJointVel(m.hip0 + i, st.qd[i]);
    m.mb->setJointPos(m.rod0 + i, st.q[kLegs + i]);
    m.mb->setJointVel(m.rod0 + i, st.qd[kLegs + i]);
    if (m.lat0 >= 0) {
      m.mb->setJointPos(m.lat0 + i, st.lateral_q[i]);
      m.mb->setJointVel(m.lat0 + i, st.lateral_qd[i]);
    }
  }
  m.pressure = st.pressure;
  m.tether_vx = st.tether_vx;
  m.tether_vy = st.tether_vy;
  m.ext_tether_vx = st.ext_tether_vx;
  m.ext_tether_vy = st.ext_tether_vy;
  m.stick = st.stick;
  m.heading_cum_cos = m.heading_cum_sin = 0;
}

void RobotSim::set_hip_angle(int leg, double q) { impl_->mb->setJointPos(impl_->hip0 + leg, q); }
void RobotSim::set_base_velocity(double vx, double vy, double vz) { impl_->mb->setBaseVel(btVector3(vx, vy, vz)); }
BulletSettings RobotSim::bullet_settings() const {
  const btMultiBody& mb = *impl_->mb;
  return {mb.getLinearDamping(), mb.getAngularDamping(), mb.getMaxCoordinateVelocity(), mb.getCanSleep()};
}

Trajectory simulate(const RobotModel& model, const SimOptions& options) {
  const Scenario& s = model.scenario;
  const Simulation& sim = s.simulation;
  RobotSim rs(model, options);
  Trajectory tr;
  tr.dt = sim.dt;
  tr.stride_period = s.gait.stride_period;
  tr.duty = s.gait.duty;
  tr.body_weight = model.total_mass * s.environment.gravity;
  check_run_size(s, "simulation");  // also for scenarios built in code: no lround overflow, no bad_alloc
  if (sim.integrator == "cvode_bdf") {
    tr.samples.reserve(static_cast<std::size_t>(sim.duration * sim.record_rate) + 2);
    tr.strobe.reserve(static_cast<std::size_t>(sim.duration / s.gait.stride_period) + 2);
    rs.impl_->run_cvode(tr);
    return tr;
  }
  const long total_steps = std::lround(sim.duration / sim.dt);
  const double half = 0.5 * sim.dt;
  const double flip = sim.flip_deg * kDeg;
  tr.samples.reserve(static_cast<std::size_t>(sim.duration * sim.record_rate) + 2);
  tr.strobe.reserve(static_cast<std::size_t>(sim.duration / s.gait.stride_period) + 2);
  SampleCursor cur;
  // Ground-reaction accumulators over every step (core/trajectory.h, Sample::grf_*): the force of
  // step n acts over [t_n, t_n + dt), so its impulse is F_n * dt exactly [N*s]; the stride peak is
  // the largest F_z of the steps since the last strobe [N]. Independent of record_rate.
  tr.grf_per_step = true;
  std::array<double, kLegs> cum_x{}, cum_prop{}, cum_brake{}, cum_swing{};
  double cum_front_corners = 0;  // the nose-dive impulse, the same way (Sample::front_corner_cum_z)
  std::array<double, kLegs> peak_z;
  peak_z.fill(-HUGE_VAL);
  const auto wall_start = std::chrono::steady_clock::now();
  for (long n = 0; n <= total_steps; ++n) {
    if (sim.max_wall_s > 0 && n % 2000 == 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count() > sim.max_wall_s) {
      tr.status = "timeout";
      break;
    }
    const double t = rs.time();
    // Forces are those acting over [t, t + dt); sample after computing them, before integrating.
    rs.impl_->compute_forces();
    const bool record = t >= cur.next_sample / sim.record_rate - half;
    const bool strobe = t >= cur.next_strobe * s.gait.stride_period - half;
    if (record || strobe) {
      Sample smp = rs.sample();
      smp.grf_cum_x = cum_x;
      smp.grf_cum_prop = cum_prop;
      smp.grf_cum_brake = cum_brake;
      smp.grf_cum_swing = cum_swing;
      smp.grf_peak_z = peak_z;
      smp.front_corner_cum_z = cum_front_corners;
      if (!file_sample(tr, cur, smp, record, strobe, rs.finite(), s.environment.ground.incline_deg * kDeg, flip)) break;
    }
    if (strobe) peak_z.fill(-HUGE_VAL);
    if (n == total_steps) break;
    rs.impl_->integrate();  // also sums the heading (Impl::heading_cum_*)
    // The contact forces that acted over the step: the explicit ones, plus the linearly implicit
    // correction (integrate()) when simulation.integrator asks for it; the recorded sample of t_n
    // reports them too.
    const RobotSim::Impl& m = *rs.impl_;
    const double cy = m.step_cos_yaw, sy = m.step_sin_yaw;  // at t_n
    if (record) tr.samples.back().contact_force = m.contact_force;
    if (strobe) tr.strobe.back().contact_force = m.contact_force;
    for (int leg = 0; leg < kLegs; ++leg) {
      const Vec3& F = m.contact_force[leg];
      const double fx = F[0] * cy + F[1] * sy;  // fore-aft force [N] (core/metrics.cpp fore_aft)
      cum_x[leg] += fx * sim.dt;
      cum_prop[leg] += std::max(fx, 0.0) * sim.dt;
      cum_brake[leg] += std::min(fx, 0.0) * sim.dt;
      if (m.valve[leg] == 0) cum_swing[leg] += fx * sim.dt;
      peak_z[leg] = std::max(peak_z[leg], F[2]);
    }
    cum_front_corners +=
        (std::abs(m.contact_force[kFrontCorners[0]][2]) + std::abs(m.contact_force[kFrontCorners[1]][2])) * sim.dt;
  }
  tr.end_time = rs.time();
  tr.steps = rs.steps();
  return tr;
}

StepResponseRun leg_step_response(const RobotModel& model, int leg, double q0, double duration, double sample_dt) {
  // The unactuated leg: valves shut, so the piston rests on its retracted stop under the preload.
  RobotModel unactuated = model;
  unactuated.scenario.pneumatics.p_max = 0.0;
  // A fixed-step response (RobotSim::step): cvode_bdf integrates whole runs only, so this small
  // closed-form experiment runs the explicit step at the design's dt.
  if (unactuated.scenario.simulation.integrator == "cvode_bdf") unactuated.scenario.simulation.integrator = "explicit";
  RobotSim rs(unactuated, SimOptions{/*fixed_base=*/true, /*contacts=*/false});
  rs.set_hip_angle(leg, q0);
  StepResponseRun out;
  const double dt = model.scenario.simulation.dt;
  const long every = std::max(1L, std::lround(sample_dt / dt));
  const long total = std::lround(duration / dt);
  for (long n = 0; n <= total; ++n) {
    if (n % every == 0) {
      out.t.push_back(rs.time());
      out.q.push_back(rs.sample().hip_q[leg]);
    }
    rs.step();
  }
  return out;
}

}  // namespace sprawl
