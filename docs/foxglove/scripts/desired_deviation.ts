// fcctl: x_d and β_d of the paper's Fig. 9-12 — the desired pose x_d relative to the reference
// pose x_r, in the reference frame, as `fcctl plot` computes them
// (fcctl.experiment.metrics.pose_deviation): R_rᵀ (p_d − p_r) [mm] and log₃(R_rᵀ R_d) [mrad].
// Both poses are logged every interface cycle with the same stamp; a pair is matched by stamp.

type Vec3 = { x: number; y: number; z: number };
type Quat = { x: number; y: number; z: number; w: number };
type Pose = { position: Vec3; orientation: Quat };
type Stamp = { sec: number; nsec?: number; nanosec?: number };
type PoseEvent = { topic: string; message: { header: { stamp: Stamp }; pose: Pose } };
type Deviation = {
  x_mm: number;
  y_mm: number;
  z_mm: number;
  alpha_mrad: number;
  beta_mrad: number;
  gamma_mrad: number;
};

export const inputs = ["/fcctl/reference_pose", "/fcctl/desired_pose"];
export const output = "/studio_script/fcctl/desired_deviation";

const latest: Record<string, { stamp: number; pose: Pose }> = {};

function nanoseconds(stamp: Stamp): number {
  return stamp.sec * 1e9 + (stamp.nsec ?? stamp.nanosec ?? 0);
}

function cross(a: Vec3, b: Vec3): Vec3 {
  return { x: a.y * b.z - a.z * b.y, y: a.z * b.x - a.x * b.z, z: a.x * b.y - a.y * b.x };
}

// R(q)ᵀ v: v rotated by the conjugate of q.
function rotateInverse(q: Quat, v: Vec3): Vec3 {
  const u = { x: -q.x, y: -q.y, z: -q.z };
  const t0 = cross(u, v);
  const t = { x: 2 * t0.x, y: 2 * t0.y, z: 2 * t0.z };
  const c = cross(u, t);
  return { x: v.x + q.w * t.x + c.x, y: v.y + q.w * t.y + c.y, z: v.z + q.w * t.z + c.z };
}

// a* ⊗ b: the rotation R_aᵀ R_b.
function relative(a: Quat, b: Quat): Quat {
  const u = { x: -a.x, y: -a.y, z: -a.z };
  const c = cross(u, b);
  return {
    x: a.w * b.x + b.w * u.x + c.x,
    y: a.w * b.y + b.w * u.y + c.y,
    z: a.w * b.z + b.w * u.z + c.z,
    w: a.w * b.w - (u.x * b.x + u.y * b.y + u.z * b.z),
  };
}

// log₃ of a unit quaternion: the rotation vector, angle in [0, π].
function rotationVector(q: Quat): Vec3 {
  const sign = q.w < 0 ? -1 : 1;
  const v = { x: sign * q.x, y: sign * q.y, z: sign * q.z };
  const w = Math.abs(q.w);
  const norm = Math.hypot(v.x, v.y, v.z);
  const scale = norm < 1e-8 ? 2 / w : (2 * Math.atan2(norm, w)) / norm;
  return { x: v.x * scale, y: v.y * scale, z: v.z * scale };
}

export default function script(event: PoseEvent): Deviation | undefined {
  latest[event.topic] = { stamp: nanoseconds(event.message.header.stamp), pose: event.message.pose };
  const reference = latest[inputs[0]];
  const desired = latest[inputs[1]];
  if (reference === undefined || desired === undefined || reference.stamp !== desired.stamp) {
    return undefined;
  }
  const r = reference.pose;
  const d = desired.pose;
  const offset = { x: d.position.x - r.position.x, y: d.position.y - r.position.y, z: d.position.z - r.position.z };
  const p = rotateInverse(r.orientation, offset);
  const phi = rotationVector(relative(r.orientation, d.orientation));
  return {
    x_mm: 1e3 * p.x,
    y_mm: 1e3 * p.y,
    z_mm: 1e3 * p.z,
    alpha_mrad: 1e3 * phi.x,
    beta_mrad: 1e3 * phi.y,
    gamma_mrad: 1e3 * phi.z,
  };
}
