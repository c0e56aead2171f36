"""A small kinematic world for controller tests: a world risk grid, the window around the chair, and an
exact check of the chair's outline against lethal cells."""

import math

import numpy as np

from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.mppi.controller import ControllerSettings, NavigationController, State
from lrm_nav.core.q500m import Footprint

WORLD = GridGeometry(0.3, 100, 70, -9.0, -10.5)  # x in [-9, 21], y in [-10.5, 10.5]


def world_grid():
    return np.zeros(WORLD.shape, dtype=np.float32)


def fill(mu, xmin, xmax, ymin, ymax, value):
    x, y = WORLD.cell_centers()
    mu[(x > xmin) & (x < xmax) & (y > ymin) & (y < ymax)] = value
    return mu


def outline_hits_lethal(mu, pose, footprint=Footprint.q500m()):
    """True when any part of the (unpadded) outline at ``pose`` lies in a lethal cell: 2 cm sampling."""
    hl, hw = footprint.length / 2, footprint.width / 2
    u, v = np.meshgrid(np.arange(-hl, hl + 1e-9, 0.02), np.arange(-hw, hw + 1e-9, 0.02))
    c, s = math.cos(pose[2]), math.sin(pose[2])
    x = pose[0] + c * u - s * v
    y = pose[1] + s * u + c * v
    col, row = WORLD.world_to_cell(x, y)
    return bool((mu[row, col] >= 1.0).any())


# The paper's MPPI (Genua et al., Sec. IV-B), unchanged: K = 1000 rollouts, H = 40 steps of 0.1 s,
# sigma_v 0.2 m/s, sigma_w 0.1 rad/s, temperature 0.4, lambda_term 12, lambda_hdg 0.5. With the global
# route leading it, these pass every controller test, so they are our defaults too (a test says so).
PAPER_MPPI = {"samples": 1000, "horizon": 40, "dt": 0.1, "sigma_v": 0.2, "sigma_w": 0.1, "temperature": 0.4,
              "risk.weight": 1.0, "terminal.weight": 12.0, "heading.weight": 0.5}


def paper_settings() -> ControllerSettings:
    """The controller as shipped, with the paper's MPPI values on top, through the same loader the node's
    params files and the study go through."""
    from lrm_nav.core.stack import MPPIControllerSettings
    from lrm_nav.io.config import load_settings

    return load_settings(MPPIControllerSettings, "mppi_controller", overrides=PAPER_MPPI).controller


def drive(mu, goal, settings=None, start=(0.0, 0.0, 0.0), steps=400, precomputed=False):
    """Close the loop: window around the chair -> controller -> perfect unicycle. Returns (poses, decisions)."""
    settings = settings or paper_settings()
    ctrl = NavigationController(settings)
    if precomputed:
        ctrl.set_precomputed("static", np.where(mu >= 1.0, 100.0, 0.0).astype(np.float32), WORLD)
        ctrl.set_precomputed("slope", np.where(mu < 1.0, mu * 100.0, 0.0).astype(np.float32), WORLD)
    ctrl.set_goal(*goal)
    return closed_loop(ctrl, lambda t, pose: mu, start, steps)


def closed_loop(ctrl, scene, start, steps, held=lambda t: False):
    """Step ``ctrl`` with the window of ``scene(t, pose)`` (a world-sized grid) around a perfect unicycle
    until it reaches or gives up its goal; while ``held(t)`` the chair does not move whatever it is
    commanded. Returns (poses, decisions)."""
    pose = np.array(start, dtype=np.float64)
    velocity = (0.0, 0.0)
    dt = ctrl.settings.mppi.dt
    poses, decisions = [pose.copy()], []
    for i in range(steps):
        mu = scene(i * dt, pose)
        window = GridGeometry.rolling_window(pose[0], pose[1], 10.0, 0.3)
        col0 = int(round((window.origin_x - WORLD.origin_x) / 0.3))
        row0 = int(round((window.origin_y - WORLD.origin_y) / 0.3))
        ctrl.set_fused(mu[row0 : row0 + window.height, col0 : col0 + window.width], window)
        decision = ctrl.step(tuple(pose), velocity, now=i * dt)
        decisions.append(decision)
        if decision.state in (State.REACHED, State.ABORTED):
            break
        v, w = (0.0, 0.0) if held(i * dt) else decision.command
        pose[0] += v * math.cos(pose[2]) * dt
        pose[1] += v * math.sin(pose[2]) * dt
        pose[2] += w * dt
        velocity = (v, w)
        poses.append(pose.copy())
    return np.array(poses), decisions
