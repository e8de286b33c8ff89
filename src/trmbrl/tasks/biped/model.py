"""The MJCF of the spring-loaded planar biped (thesis Table 4.1, §4.3.1), built in code.

Construction, one leg (both legs hang from the same hip point, 0.06 m apart in y so the
renderer shows both; nothing moves in y):

* **Boom.** The torso has a slide-x, slide-z, hinge-pitch root (the boom's xz-plane
  constraint). Pitch is about -y, so θ_T > 0 leans the torso back (see kinematics.py).
* **Series-elastic actuators, Eq. (A.13).** Each actuator is a chain
  torso → rotor (hinge ``act``) → link (hinge ``spr``; for actuator 2 with the tendon
  linkage, a spring tendon, see below). The ``act`` joint is the motor
  side: it carries the reflected rotor inertia (armature) and a MuJoCo ``velocity``
  actuator, τ = k_v (u - θ̇^act), clamped to ±``motor_torque``, with u ∈ ±6 rad/s. The
  ``spr`` joint is the spring: a passive joint stiffness k = 150 Nm/rad about
  ``springref`` 0. The link angle is therefore exactly θ = θ^act + θ^spr, the spring
  torque acts between rotor and link (not torso and link), and the spring energy is
  ½kθ_spr². With ``implicitfast`` the servo's damping k_v is integrated implicitly, so a
  stiff servo (a near-ideal velocity source) costs no stability.
* **Parallel linkage.** Actuator 1 drives the thigh, actuator 2 the lever. The shin hangs
  from the thigh at the knee and carries a crank of length l_knee at θ_knee = 110° to the
  shin. Since l_rod = l_thigh and l_lever = l_knee, lever-rod-crank-thigh is a
  parallelogram: the crank stays parallel to the lever, so θ2 = θ1 + q_knee - θ_knee.
  Two constructions are offered (``linkage``):

  - ``"tendon"`` (default): an exactly equivalent kinematic construction. Actuator 2's
    spring is a MuJoCo fixed tendon of stiffness k over the joints
    (act1 + spr1 + knee - act2), whose length minus θ_knee *is* θ2^spr = θ2 - θ2^act, so
    the spring torque acts on the shin (through the parallelogram) and on rotor 2. The
    A.2 maps then hold exactly at every instant and the model is exactly conservative;
    the lever's and rod's light masses ride on rotor 2 and the thigh (the rod translates
    with the thigh; the lever turns with θ2^act, off by the spring deflection).
  - ``"equality"``: the physical lever and rod bodies, the loop closed at the crank tip by
    a ``connect`` equality constraint between two sites (so independent of qpos0). MuJoCo
    constraints are soft with a time constant ≥ 2 timesteps: at the default timestep the
    foot drifts ~1-3 mm from the A.2 prediction during fast motion and the constraint
    dissipates energy; both vanish as the timestep shrinks (tested with RK4, 0.2 ms).

* **Feet.** A sphere of radius ``foot_radius`` at the shin tip; a ``touch`` sensor site
  around it gives the foot's normal contact force. Only feet and torso collide.

* **Numerics (defaults).** timestep 1.25 ms (20 substeps per 25 ms control step),
  ``implicitfast`` integrator, Newton solver, pyramidal friction cones, contact solref
  (2.5 ms, 1) = the stiffest MuJoCo allows at this timestep, solimp (0.99, 0.999, 1 mm).
  At 2.5 ms the model blew up under random bang-bang ±6 rad/s commands; at 1.25 ms it did
  not (4 seeds x 10 s) and 5 cm drops penetrate < 1 mm (speed: benchmarks/bench_biped.py
  and the README).

The total mass is ``mass`` (11.25 kg, Table 4.1): light legs (0.45 kg each), the rest in
the torso, whose centre of mass sits at the hip (an explicit inertial; the torso box is
drawn above the hip and only collides with the ground after a fall).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from trmbrl.errors import ConfigError
from trmbrl.tasks.biped import kinematics as kin

LEGS = ("left", "right")

#: Token mass of each rotor body [kg]; its rotational inertia is the joint armature.
ROTOR_MASS = 1e-3

#: Hardware joint limits (§4.3.4) used as motor hard stops on θ^act [deg].
THETA1_RANGE_DEG = (36.5, 143.5)
THETA2_RANGE_DEG = (-40.5, 83.5)


@dataclass(frozen=True)
class BipedModelConfig:
    """Physical and numerical parameters of the MJCF.

    Attributes:
        mass: Total robot mass [kg] (Table 4.1).
        leg_link_mass: Mass of each thigh, shin, lever and rod link [kg] ("light legs").
        foot_mass: Mass of each foot sphere [kg].
        torso_inertia: Torso rotational inertia about its CoM (at the hip) [kg m^2]; its
            pitch entry is what matters in the plane.
        spring_stiffness: k of every series spring [Nm/rad] (Table 4.1).
        spring_damping: Viscous damping across each series spring [Nm s/rad]; about 10 %
            of critical for the body bouncing on its stance legs.
        joint_damping: Viscous damping of the passive knee and rod joints [Nm s/rad].
        joint_friction: Coulomb friction (MuJoCo frictionloss) of the spring, knee and rod
            joints [Nm].
        motor_armature: Reflected rotor inertia on each ``act`` joint [kg m^2].
        motor_kv: Velocity-servo gain k_v [Nm s/rad].
        motor_torque: Servo torque limit [Nm].
        motor_vel_limit: Velocity command limit [rad/s] (§4.3.1).
        motor_stops: Put the hardware joint limits on θ^act as hard stops.
        foot_radius: Foot sphere radius [m].
        ground_friction: Sliding friction coefficient foot-ground.
        timestep: Physics timestep [s].
        integrator: MuJoCo integrator name ("implicitfast", "RK4", "Euler", "implicit").
        contact_solref: Contact (timeconst [s], dampratio); MuJoCo clamps timeconst to
            at least 2 timesteps, so the default is as stiff as the timestep allows.
        contact_solimp: Contact impedance (d0, dwidth, width).
        eq_solref: Linkage-constraint (timeconst [s], dampratio).
        eq_solimp: Linkage-constraint impedance (d0, dwidth, width).
        fixed_torso: Weld the torso in the air (no root joints) at ``torso_height``.
        torso_height: Height of the fixed torso [m] (only with ``fixed_torso``).
        lock_motors: Remove the ``act`` joints; rotors are then rigid at ``locked_act``.
        locked_act: θ^act per leg and actuator, ((θ1, θ2) left, (θ1, θ2) right) [rad].
        gravity: Gravity magnitude [m/s^2] (Table 4.1).
        linkage: "tendon" (exact kinematic parallelogram, the default) or "equality"
            (physical lever and rod closed by a ``connect`` constraint); see the module doc.
        hfield: (nrow, ncol, size_x, size_y, size_z, base) of a terrain height field, or
            None for a flat plane.
    """

    mass: float = 11.25
    leg_link_mass: float = 0.1
    foot_mass: float = 0.05
    torso_inertia: float = 0.2
    spring_stiffness: float = 150.0
    spring_damping: float = 0.5
    joint_damping: float = 0.05
    joint_friction: float = 0.02
    motor_armature: float = 0.02
    motor_kv: float = 400.0
    motor_torque: float = 60.0
    motor_vel_limit: float = 6.0
    motor_stops: bool = True
    foot_radius: float = 0.02
    ground_friction: float = 1.0
    timestep: float = 0.00125
    integrator: str = "implicitfast"
    contact_solref: tuple[float, float] = (0.0025, 1.0)
    contact_solimp: tuple[float, float, float] = (0.99, 0.999, 0.001)
    eq_solref: tuple[float, float] = (0.005, 1.0)
    eq_solimp: tuple[float, float, float] = (0.99, 0.999, 0.001)
    fixed_torso: bool = False
    torso_height: float = 0.8
    lock_motors: bool = False
    locked_act: tuple[tuple[float, float], tuple[float, float]] = field(default=((0.0, 0.0), (0.0, 0.0)))
    gravity: float = 9.807
    linkage: str = "tendon"
    hfield: tuple[int, int, float, float, float, float] | None = None

    def __post_init__(self):
        if self.linkage not in ("tendon", "equality"):
            raise ConfigError(f"linkage must be 'tendon' or 'equality', got {self.linkage!r}")

    @property
    def torso_mass(self) -> float:
        """Torso mass [kg]: the total minus 2 legs x (links, crank, foot, rotors)."""
        return self.mass - 2.0 * (4.0 * self.leg_link_mass + self.foot_mass + 2 * ROTOR_MASS)


def _f(*xs) -> str:
    return " ".join(f"{x:.10g}" for x in xs)


def _rot_y(angle: float) -> str:
    # quaternion of a rotation about +y, MuJoCo order (w, x, y, z)
    return _f(math.cos(angle / 2), 0.0, math.sin(angle / 2), 0.0)


def _link(name: str, length: float, mass: float, radius: float, rgba: str) -> str:
    # capsule along the body's +x from 0 to `length`; inertia from the explicit mass
    return (
        f'<geom name="{name}" type="capsule" fromto="0 0 0 {length:.10g} 0 0" '
        f'size="{radius}" mass="{mass:.10g}" contype="0" conaffinity="0" rgba="{rgba}"/>'
    )


def _rotor(cfg: BipedModelConfig, leg: int, name: str, rng_deg, extra_mass: float = 0.0) -> str:
    """Opening XML of a rotor body and its motor-side ``act`` joint (absent when locked)."""
    side = LEGS[leg]
    lock = cfg.locked_act[leg][0 if name == "1" else 1]
    rotor_q = f' quat="{_rot_y(lock)}"' if cfg.lock_motors else ""
    # the rotor's inertia is the joint armature; the body only needs a token mass
    mass = ROTOR_MASS + extra_mass
    inertia = 1e-6 + extra_mass * (0.5 * kin.L_LEVER) ** 2
    com = 0.5 * kin.L_LEVER if extra_mass else 0.0
    out = [
        f'<body name="rotor{name}_{side}"{rotor_q}>',
        f'<inertial pos="{com:.6g} 0 0" mass="{mass:.10g}" diaginertia="{_f(inertia, inertia, inertia)}"/>',
    ]
    if not cfg.lock_motors:
        limited = "true" if cfg.motor_stops else "false"
        lo, hi = (math.radians(v) for v in rng_deg)
        out.append(
            f'<joint name="act{name}_{side}" type="hinge" axis="0 1 0" '
            f'armature="{cfg.motor_armature}" limited="{limited}" range="{_f(lo, hi)}" '
            'damping="0" frictionloss="0"/>'
        )
    return "\n".join(out)


def _spring_joint(cfg: BipedModelConfig, name: str, side: str) -> str:
    return (
        f'<joint name="spr{name}_{side}" type="hinge" axis="0 1 0" '
        f'stiffness="{cfg.spring_stiffness}" springref="0" damping="{cfg.spring_damping}"/>'
    )


def _leg(cfg: BipedModelConfig, leg: int) -> str:
    side = LEGS[leg]
    y = 0.06 if leg == 0 else -0.06
    lm, r = cfg.leg_link_mass, 0.012
    c_thigh, c_lever = (
        ("0.2 0.45 0.8 1", "0.9 0.6 0.1 1") if leg == 0 else ("0.55 0.7 0.9 1", "0.95 0.8 0.5 1")
    )
    crank = (kin.L_KNEE * math.cos(kin.THETA_KNEE), 0.0, kin.L_KNEE * math.sin(kin.THETA_KNEE))
    physical = cfg.linkage == "equality"
    # tendon linkage: the rod (parallel to the thigh) rides on the thigh, the lever on rotor 2
    thigh_mass = lm if physical else 1.5 * lm
    fr = cfg.foot_radius
    thigh = f"""{_rotor(cfg, leg, "1", THETA1_RANGE_DEG)}
    <body name="link1_{side}">
      {_spring_joint(cfg, "1", side)}
      {_link(f"thigh_{side}", kin.L_THIGH, thigh_mass, r, c_thigh)}
      <body name="shin_{side}" pos="{kin.L_THIGH} 0 0">
        <joint name="knee_{side}" type="hinge" axis="0 1 0"/>
        {_link(f"shin_{side}", kin.L_SHIN, lm, r, c_thigh)}
        <geom name="crank_{side}" type="capsule" fromto="0 0 0 {_f(*crank)}" size="{r * 0.8}"
              mass="{lm:.10g}" contype="0" conaffinity="0" rgba="{c_lever}"/>
        <site name="crank_tip_{side}" pos="{_f(*crank)}" size="0.005"/>
        <body name="foot_{side}" pos="{kin.L_SHIN} 0 0">
          <geom name="foot_{side}" type="sphere" size="{fr}" mass="{cfg.foot_mass}"
                contype="1" conaffinity="0" condim="3" friction="{cfg.ground_friction} 0.005 0.0001"
                rgba="0.15 0.15 0.15 1"/>
          <site name="foot_{side}" pos="0 0 0" size="{fr * 1.5}" type="sphere" rgba="0 0 0 0"/>
        </body>
      </body>
    </body>
  </body>"""
    if physical:
        lever = f"""{_rotor(cfg, leg, "2", THETA2_RANGE_DEG)}
    <body name="link2_{side}">
      {_spring_joint(cfg, "2", side)}
      {_link(f"lever_{side}", kin.L_LEVER, 0.5 * lm, r, c_lever)}
      <body name="rod_{side}" pos="{kin.L_LEVER} 0 0">
        <joint name="rod_{side}" type="hinge" axis="0 1 0"/>
        {_link(f"rod_{side}", kin.L_ROD, 0.5 * lm, r * 0.6, c_lever)}
        <site name="rod_tip_{side}" pos="{kin.L_ROD} 0 0" size="0.005"/>
      </body>
    </body>
  </body>"""
    else:
        lever = f"""{_rotor(cfg, leg, "2", THETA2_RANGE_DEG, extra_mass=0.5 * lm)}
  </body>"""
    return f"""
<body name="hip_{side}" pos="0 {y} 0">
  {thigh}
  {lever}
</body>"""


def _spring2_tendon(cfg: BipedModelConfig, leg: int) -> str:
    """Fixed tendon whose length minus θ_knee is θ2^spr = θ1 + knee - θ_knee - θ2^act."""
    side = LEGS[leg]
    rest = kin.THETA_KNEE
    joints = [f'<joint joint="spr1_{side}" coef="1"/>', f'<joint joint="knee_{side}" coef="1"/>']
    if cfg.lock_motors:
        lock1, lock2 = cfg.locked_act[leg]
        rest = kin.THETA_KNEE + lock2 - lock1
    else:
        joints += [f'<joint joint="act1_{side}" coef="1"/>', f'<joint joint="act2_{side}" coef="-1"/>']
    return (
        f'<fixed name="spring2_{side}" stiffness="{cfg.spring_stiffness}" '
        f'springlength="{rest:.12g}" damping="{cfg.spring_damping}" '
        f'frictionloss="{cfg.joint_friction}">' + "".join(joints) + "</fixed>"
    )


def build_mjcf(cfg: BipedModelConfig = BipedModelConfig()) -> str:
    """Return the MJCF XML string of the biped for ``cfg``."""
    dmp, fric = cfg.joint_damping, cfg.joint_friction
    if cfg.fixed_torso:
        root = f'<body name="torso" pos="0 0 {cfg.torso_height}">'
    else:
        root = (
            '<body name="torso" pos="0 0 0">\n'
            '<joint name="root_x" type="slide" axis="1 0 0" damping="0" frictionloss="0"/>\n'
            '<joint name="root_z" type="slide" axis="0 0 1" damping="0" frictionloss="0"/>\n'
            '<joint name="root_pitch" type="hinge" axis="0 -1 0" damping="0" frictionloss="0"/>'
        )
    if cfg.hfield is None:
        floor_asset = ""
        floor = (
            '<geom name="floor" type="plane" size="0 0 0.05" material="grid" '
            'contype="0" conaffinity="1" condim="3"/>'
        )
    else:
        nrow, ncol, sx, sy, sz, base = cfg.hfield
        floor_asset = f'<hfield name="terrain" nrow="{nrow}" ncol="{ncol}" size="{_f(sx, sy, sz, base)}"/>'
        floor = (
            f'<geom name="floor" type="hfield" hfield="terrain" pos="{sx - 1.0:.6g} 0 0" '
            'material="grid" contype="0" conaffinity="1" condim="3"/>'
        )
    actuators, sensors, equality = [], [], []
    tendons = [] if cfg.linkage == "equality" else [_spring2_tendon(cfg, leg) for leg in (0, 1)]
    for side in LEGS:
        if not cfg.lock_motors:
            for a in ("1", "2"):
                actuators.append(
                    f'<velocity name="motor{a}_{side}" joint="act{a}_{side}" kv="{cfg.motor_kv}" '
                    f'ctrlrange="{_f(-cfg.motor_vel_limit, cfg.motor_vel_limit)}" '
                    f'forcerange="{_f(-cfg.motor_torque, cfg.motor_torque)}"/>'
                )
        sensors.append(f'<touch name="touch_{side}" site="foot_{side}"/>')
        sensors.append(f'<jointpos name="spring1_{side}" joint="spr1_{side}"/>')
        if cfg.linkage == "equality":
            sensors.append(f'<jointpos name="spring2_{side}" joint="spr2_{side}"/>')
        else:
            sensors.append(f'<tendonpos name="spring2_{side}" tendon="spring2_{side}"/>')
        if cfg.linkage == "equality":
            equality.append(
                f'<connect name="linkage_{side}" site1="rod_tip_{side}" site2="crank_tip_{side}" '
                f'solref="{_f(*cfg.eq_solref)}" solimp="{_f(*cfg.eq_solimp)}"/>'
            )
    if not cfg.fixed_torso:
        sensors.append('<jointpos name="torso_pitch" joint="root_pitch"/>')
    torso_box = _f(0.07, 0.09, 0.1)
    return f"""<mujoco model="spring_biped">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{cfg.timestep}" integrator="{cfg.integrator}" gravity="0 0 {-cfg.gravity}"
          cone="pyramidal" jacobian="dense"/>
  <default>
    <joint damping="{dmp}" frictionloss="{fric}"/>
    <geom solref="{_f(*cfg.contact_solref)}" solimp="{_f(*cfg.contact_solimp)}"/>
  </default>
  <visual><global offwidth="1280" offheight="720"/></visual>
  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.55 0.7 0.88" rgb2="0.95 0.97 1" width="256"
             height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.85 0.88" rgb2="0.7 0.74 0.78"
             width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="8 8" texuniform="true"/>
    {floor_asset}
  </asset>
  <worldbody>
    <light pos="0 -2 3" dir="0 1 -1" directional="true"/>
    {floor}
    {root}
      <inertial pos="0 0 0" mass="{cfg.torso_mass:.10g}"
                diaginertia="{_f(cfg.torso_inertia, cfg.torso_inertia, cfg.torso_inertia)}"/>
      <geom name="torso" type="box" size="{torso_box}" pos="0 0 0.11" mass="0"
            contype="1" conaffinity="0" rgba="0.35 0.35 0.4 1"/>
      <site name="hip" pos="0 0 0" size="0.01"/>
      <camera name="side" mode="trackcom" pos="0 -1.6 0.3" xyaxes="1 0 0 0 0.25 1"/>
      {_leg(cfg, 0)}
      {_leg(cfg, 1)}
    </body>
  </worldbody>
  <equality>
    {chr(10).join(equality)}
  </equality>
  <tendon>
    {chr(10).join(tendons)}
  </tendon>
  <actuator>
    {chr(10).join(actuators)}
  </actuator>
  <sensor>
    {chr(10).join(sensors)}
  </sensor>
</mujoco>
"""
