// fcctl: the force the robot exerts along the tcp z axis, as the lower panel of Fig. 9/10 and
// 11/12 shows it: −f_z of the ground-truth contact wrench on the tool (/fcctl/contact/wrench,
// tcp frame) [N].

type Vec3 = { x: number; y: number; z: number };
type WrenchEvent = { topic: string; message: { wrench: { force: Vec3; torque: Vec3 } } };
type Force = { force_n: number };

export const inputs = ["/fcctl/contact/wrench"];
export const output = "/studio_script/fcctl/contact_force";

export default function script(event: WrenchEvent): Force {
  return { force_n: -event.message.wrench.force.z };
}
