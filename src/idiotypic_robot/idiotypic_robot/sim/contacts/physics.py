"""pymunk contacts (sim.yaml `contact_model: physics`): the contact solver has the last word.

A kinematic "drive" body carries the commanded velocity (ramped by the acceleration limits)
and pulls the robot along through a pivot joint and a gear joint, so when the robot meets a
wall the solver pushes back and, with wall_friction, lets it slide along it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import pymunk

from idiotypic_robot.sim.geometry import Point
from idiotypic_robot.sim.params import SimParams
from idiotypic_robot.sim.world import model as wmod
from idiotypic_robot.sim.world.model import World

ROBOT = 1  # pymunk collision type of the robot's shape
DRIVE_ACCEL = 60.0  # m/s^2 (and rad/s^2 per kg m^2) the drive joints may apply: wheels grip
SOLVER_ITERATIONS = 10
COLLISION_SLOP = 0.001  # m (pymunk's default of 0.1 assumes pixels)
GEAR_FORCE_FACTOR = 4.0  # the gear joint's torque limit, in units of moment x DRIVE_ACCEL


class PhysicsContacts:
    """The robot base as a pymunk body: pose, achieved velocity and the stall flag."""

    def __init__(self, world: World, params: SimParams) -> None:
        self.params = p = params
        space = pymunk.Space()
        space.iterations = SOLVER_ITERATIONS
        space.collision_slop = COLLISION_SLOP
        space.damping = 1.0
        self._space = space
        for poly in wmod.static_polygons(world):
            self._add_static(pymunk.Poly(space.static_body, poly))
        for cyl in world.cylinders:
            self._add_static(pymunk.Circle(space.static_body, cyl.radius, cyl.center))
        body = pymunk.Body(p.robot_mass, pymunk.moment_for_box(p.robot_mass,
                                                               (p.robot_length, p.robot_width)))
        body.position = (world.start.x, world.start.y)
        body.angle = math.radians(world.start.yaw_deg)
        shape = pymunk.Poly.create_box(body, (p.robot_length, p.robot_width))
        shape.friction = p.wall_friction
        shape.collision_type = ROBOT
        self._touching = False
        space.on_collision(ROBOT, None, post_solve=self._on_contact)
        drive = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        pivot = pymunk.PivotJoint(drive, body, (0.0, 0.0), (0.0, 0.0))
        pivot.max_bias = 0.0
        pivot.max_force = p.robot_mass * DRIVE_ACCEL
        gear = pymunk.GearJoint(drive, body, 0.0, 1.0)
        gear.max_bias = 0.0
        gear.max_force = body.moment * DRIVE_ACCEL * GEAR_FORCE_FACTOR
        space.add(body, shape, drive, pivot, gear)
        self._body, self._drive = body, drive

    def _on_contact(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        self._touching = True

    def _add_static(self, shape: pymunk.Shape) -> None:
        shape.friction = self.params.wall_friction
        self._space.add(shape)

    @property
    def pose(self) -> tuple[float, float, float]:
        """(x, y, yaw) with yaw unwrapped."""
        b = self._body
        return b.position.x, b.position.y, b.angle

    @property
    def velocity(self) -> tuple[float, float]:
        """Achieved (forward m/s, yaw rate rad/s) in the robot frame."""
        b = self._body
        a = b.angle
        return (b.velocity.x * math.cos(a) + b.velocity.y * math.sin(a), b.angular_velocity)

    def add_polygon(self, poly: Sequence[Point]) -> None:
        self._add_static(pymunk.Poly(self._space.static_body, poly))

    def step(self, v: float, w: float, dv: float, dw: float) -> bool:
        """One control tick towards command (v, w), wheel changes limited to dv, dw per
        substep; True if the robot touched something and fell short of the commanded motion."""
        p = self.params
        dt = p.substep_dt
        body, drive, space = self._body, self._drive, self._space
        exp_lin = exp_rot = 0.0
        self._touching = False
        pos0 = body.position
        ang0 = body.angle
        # The wheels turn at the speed the body achieved: a blocked robot's motors stall, so
        # a new command ramps from rest, not from the speed it could not reach.
        vk, wk = self.velocity
        for _ in range(p.substeps):
            vk += min(max(v - vk, -dv), dv)
            wk += min(max(w - wk, -dw), dw)
            a = body.angle
            drive.velocity = (vk * math.cos(a), vk * math.sin(a))
            drive.angular_velocity = wk
            space.step(dt)
            exp_lin += vk * dt
            exp_rot += wk * dt
        pos = body.position
        got_rot = body.angle - ang0
        mid = ang0 + got_rot / 2.0
        got_lin = (pos.x - pos0.x) * math.cos(mid) + (pos.y - pos0.y) * math.sin(mid)
        return self._touching and (
            (abs(exp_lin) >= p.stall_min_speed * p.control_dt
             and got_lin / exp_lin < p.stall_fraction)
            or (abs(exp_rot) >= p.stall_min_rate * p.control_dt
                and got_rot / exp_rot < p.stall_fraction))
