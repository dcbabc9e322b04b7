"""The servo loop compiled with numba: a ball held by spherical fingertips.

The same simulation as :func:`graspplan.servo.simulate.integrate` (the numpy reference) for the
case of the paper's experiments -- a sphere object, spherical fingertips, the simplified g3
(Problem 5) and Montana's equations in their closed form on spheres -- with the whole time loop
inside compiled code. :mod:`graspplan.servo.engine` packs the inputs, calls :func:`servo_loop` and
unpacks the results; it decides when this path applies.

Closed forms used (both bodies are spheres, so ``K = I / R``, ``K~ = R_psi K R_psi = K``):

- Gauss frame at (u, v) on a sphere of radius R: ``x = (-su cv, -su sv, cu)``, ``y = (sv, -cv, 0)``,
  ``n = (cu cv, cu sv, su)``; ``M = diag(R, -R cu)``, ``T = (0, -tan u / R)``.
- rolling inversion: ``(-omega_y, omega_x) = (1/R_o + 1/r) R_psi M_o alpha_o_dot``;
- Montana: ``M_f alpha_f_dot = kappa^-1 (rho - v / R_o)``,
  ``M_o alpha_o_dot = kappa^-1 R_psi (rho + v / r)``, ``kappa = 1/R_o + 1/r``,
  ``rho = (-omega_y, omega_x)``, ``psi_dot = omega_z + T_f M_f alpha_f_dot + T_o M_o alpha_o_dot``.

Data layout (one row per finger; all arrays float64 and C-contiguous, so numba compiles one
specialisation):

- state ``(k, STATE_SIZE)``: fingertip rotation (9, row-major), fingertip centre (3), alpha_o (2),
  alpha_f (2), psi, normal force;
- rates ``(k, RATE_SIZE)``: the fingertip's angular (3) and linear (3) velocity (motion part),
  alpha_o_dot (2), alpha_f_dot (2), psi_dot, force rate;
- parameters ``(PARAMETER_SIZE,)``: see the ``P_*`` indices.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# state columns
S_ROTATION, S_POSITION, S_OBJECT, S_FINGER, S_ANGLE, S_FORCE, STATE_SIZE = 0, 9, 12, 14, 16, 17, 18
# rate columns
R_ANGULAR, R_LINEAR, R_OBJECT, R_FINGER, R_ANGLE, R_FORCE, RATE_SIZE = 0, 3, 6, 8, 10, 11, 12
# command columns (what the series records besides the state)
C_VELOCITY, C_ROLLING, C_POINT, COMMAND_SIZE = 0, 6, 8, 11
# parameters
(P_OBJECT_RADIUS, P_FINGER_RADIUS, P_GAIN, P_COMPLIANCE, P_STIFFNESS, P_TORQUE_SCALE, P_CENTER, P_CHART_LIMIT,
 P_TIME_STEP, P_FORCES, P_HEUN, PARAMETER_SIZE) = (0, 1, 2, 3, 4, 5, 6, 9, 10, 11, 12, 13)
# error record: [step, which (0 object, 1 fingertip), finger, u, v]
ERROR_SIZE = 5
# memory: [previous segment (-1: none), recorded rows]
MEMORY_SIZE = 2


@njit(cache=True)
def rotation_exp(w0, w1, w2, out):
    """Rodrigues' formula for the rotation vector (w0, w1, w2) into the (3, 3) ``out``; the
    series below theta^2 = 1e-4 as in :func:`graspplan.servo.motion.rotation_exp`."""
    theta2 = w0 * w0 + w1 * w1 + w2 * w2
    if theta2 < 1e-4:
        a = 1.0 - theta2 * (1.0 / 6.0 - theta2 / 120.0)
        b = 0.5 - theta2 * (1.0 / 24.0 - theta2 / 720.0)
    else:
        theta = math.sqrt(theta2)
        a = math.sin(theta) / theta
        b = (1.0 - math.cos(theta)) / theta2
    w = (w0, w1, w2)
    diagonal = 1.0 - b * theta2
    for i in range(3):
        for j in range(3):
            out[i, j] = b * w[i] * w[j]
        out[i, i] += diagonal
    out[0, 1] -= a * w2
    out[0, 2] += a * w1
    out[1, 0] += a * w2
    out[1, 2] -= a * w0
    out[2, 0] -= a * w1
    out[2, 1] += a * w0


@njit(cache=True)
def segment_of(times, t):
    """Index of the motion segment holding time t (``ObjectMotion.segment``)."""
    count = 0
    for boundary in times:
        if boundary <= t:
            count += 1
    segment = count - 1
    last = len(times) - 2
    if segment > last:
        segment = last
    if segment < 0:
        segment = 0
    return segment


@njit(cache=True)
def object_pose(times, positions, rotations, velocities, angular, turning, segment, t, rotation, position, work):
    """The object's pose at time t on ``segment`` (``ObjectMotion.pose``) into rotation (3, 3)
    and position (3,); ``work`` is a (3, 3) scratch array."""
    elapsed = t - times[segment]
    for i in range(3):
        position[i] = positions[segment, i] + velocities[segment, i] * elapsed
    if turning[segment] == 0:
        for i in range(3):
            for j in range(3):
                rotation[i, j] = rotations[segment, i, j]
        return
    rotation_exp(angular[segment, 0] * elapsed, angular[segment, 1] * elapsed, angular[segment, 2] * elapsed, work)
    for i in range(3):
        for j in range(3):
            rotation[i, j] = work[i, 0] * rotations[segment, 0, j] + work[i, 1] * rotations[segment, 1, j] + work[
                i, 2
            ] * rotations[segment, 2, j]


@njit(cache=True)
def sphere_frame(radius, u, v, frame):
    """Gauss frame (columns x, y, n) at (u, v) on a sphere into the (3, 3) ``frame``; returns
    cos u."""
    cu, su, cv, sv = math.cos(u), math.sin(u), math.cos(v), math.sin(v)
    frame[0, 0], frame[1, 0], frame[2, 0] = -su * cv, -su * sv, cu
    frame[0, 1], frame[1, 1], frame[2, 1] = sv, -cv, 0.0
    frame[0, 2], frame[1, 2], frame[2, 2] = cu * cv, cu * sv, su
    return cu


@njit(cache=True)
def check_charts(state, limit, error):
    """1 (with ``error[1:]`` filled) if a contact is within the chart limit of a pole, object
    contacts first (as ``sphere_pair_forms``), else 0."""
    k = state.shape[0]
    for which in range(2):
        column = S_OBJECT if which == 0 else S_FINGER
        for i in range(k):
            u = state[i, column]
            if not abs(math.cos(u)) >= limit:
                error[1], error[2], error[3], error[4] = which, i, u, state[i, column + 1]
                return 1
    return 0


@njit(cache=True)
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
def _rotate(rotation, a0, a1, a2):
    """``rotation @ a`` for a (3, 3) array and a 3-vector given by its components."""
    return (
        rotation[0, 0] * a0 + rotation[0, 1] * a1 + rotation[0, 2] * a2,
        rotation[1, 0] * a0 + rotation[1, 1] * a1 + rotation[1, 2] * a2,
        rotation[2, 0] * a0 + rotation[2, 1] * a1 + rotation[2, 2] * a2,
    )


@njit(cache=True)
def servo_rates(state, parameters, desired, rotation, position, velocity, angular, rates, command, frames, error):
    """One evaluation of the servo law (eq. 22) and of the plant (Montana's forward equations).

    Writes the rates (k, RATE_SIZE) and the command (k, COMMAND_SIZE); ``frames`` is a
    (k, 3, 3) scratch array (the object's Gauss frames). Returns ``(status, g3)``: status 1 (with
    ``error`` filled) where a contact is at a pole of its chart.
    """
    k = state.shape[0]
    if check_charts(state, parameters[P_CHART_LIMIT], error):
        return 1, 0.0
    R = parameters[P_OBJECT_RADIUS]
    r = parameters[P_FINGER_RADIUS]
    L = parameters[P_TORQUE_SCALE]
    gain = parameters[P_GAIN]
    o0, o1, o2 = parameters[P_CENTER], parameters[P_CENTER + 1], parameters[P_CENTER + 2]
    # g3 = |sum nu_i|^2 + |sum p_i x nu_i|^2 / L^2 (simplified_analytic_center), nu_i = -n_i
    f0 = f1 = f2 = 0.0
    m0 = m1 = m2 = 0.0
    for i in range(k):
        sphere_frame(R, state[i, S_OBJECT], state[i, S_OBJECT + 1], frames[i])
        n0, n1, n2 = frames[i, 0, 2], frames[i, 1, 2], frames[i, 2, 2]
        f0 -= n0
        f1 -= n1
        f2 -= n2
        c0, c1, c2 = _cross(R * n0 - o0, R * n1 - o1, R * n2 - o2, -n0, -n1, -n2)
        m0 += c0
        m1 += c1
        m2 += c2
    m0, m1, m2 = m0 / L, m1 / L, m2 / L
    g3 = f0 * f0 + f1 * f1 + f2 * f2 + m0 * m0 + m1 * m1 + m2 * m2
    inverse_R = 1.0 / R
    kappa = inverse_R + 1.0 / r
    inverse_kappa = 1.0 / kappa
    v_o0, v_o1, v_o2 = velocity[0], velocity[1], velocity[2]
    w_o0, w_o1, w_o2 = angular[0], angular[1], angular[2]
    for i in range(k):
        x0, x1, x2 = frames[i, 0, 0], frames[i, 1, 0], frames[i, 2, 0]
        y0, y1, y2 = frames[i, 0, 1], frames[i, 1, 1], frames[i, 2, 1]
        n0, n1, n2 = frames[i, 0, 2], frames[i, 1, 2], frames[i, 2, 2]
        cu, su = x2, n2  # x = (-su cv, -su sv, cu), n = (cu cv, cu sv, su)
        # the gradient: d g3 / d p_i and d g3 / d n_i (outward), chained to (u, v) by
        # M^T (E^T g_p + K^T E^T g_n) with K = I / R, M = diag(R, -R cu)
        p0, p1, p2 = R * n0 - o0, R * n1 - o1, R * n2 - o2
        g0, g1, g2 = _cross(-n0, -n1, -n2, m0, m1, m2)
        gp0, gp1, gp2 = 2.0 * g0 / L, 2.0 * g1 / L, 2.0 * g2 / L
        h0, h1, h2 = _cross(m0, m1, m2, p0, p1, p2)
        gn0, gn1, gn2 = -(2.0 * f0 + 2.0 * h0 / L), -(2.0 * f1 + 2.0 * h1 / L), -(2.0 * f2 + 2.0 * h2 / L)
        inner0 = x0 * gp0 + x1 * gp1 + x2 * gp2 + inverse_R * (x0 * gn0 + x1 * gn1 + x2 * gn2)
        inner1 = y0 * gp0 + y1 * gp1 + y2 * gp2 + inverse_R * (y0 * gn0 + y1 * gn1 + y2 * gn2)
        metric_v = -R * cu
        rate_u = -gain * (R * inner0)
        rate_v = -gain * (metric_v * inner1)
        # rolling inversion: (-omega_y, omega_x) = kappa R_psi M_o alpha_o_dot
        psi = state[i, S_ANGLE]
        c, s = math.cos(psi), math.sin(psi)
        a0, a1 = R * rate_u, metric_v * rate_v
        rolled0 = kappa * (c * a0 - s * a1)
        rolled1 = kappa * (-s * a0 - c * a1)
        omega_x, omega_y = rolled1, -rolled0
        # L_f axes in the palm frame: rotation @ [x y n] @ R_psi3 (columns x_f, y_f, z_f = -n)
        ax0, ax1, ax2 = _rotate(rotation, c * x0 - s * y0, c * x1 - s * y1, c * x2 - s * y2)
        ay0, ay1, ay2 = _rotate(rotation, -s * x0 - c * y0, -s * x1 - c * y1, -s * x2 - c * y2)
        az0, az1, az2 = _rotate(rotation, -n0, -n1, -n2)
        wr0 = omega_x * ax0 + omega_y * ay0
        wr1 = omega_x * ax1 + omega_y * ay1
        wr2 = omega_x * ax2 + omega_y * ay2
        q0, q1, q2 = _rotate(rotation, R * n0, R * n1, R * n2)
        c0, c1, c2 = position[0] + q0, position[1] + q1, position[2] + q2  # contact point, palm frame
        e0, e1, e2 = state[i, S_POSITION], state[i, S_POSITION + 1], state[i, S_POSITION + 2]  # fingertip centre
        l0, l1, l2 = _cross(w_o0, w_o1, w_o2, e0 - position[0], e1 - position[1], e2 - position[2])
        t0, t1, t2 = _cross(wr0, wr1, wr2, e0 - c0, e1 - c1, e2 - c2)
        wf0, wf1, wf2 = w_o0 + wr0, w_o1 + wr1, w_o2 + wr2
        vf0, vf1, vf2 = v_o0 + l0 + t0, v_o1 + l1 + t1, v_o2 + l2 + t2
        push = 0.0
        if parameters[P_FORCES] != 0.0:
            push = parameters[P_COMPLIANCE] * (desired[i] - state[i, S_FORCE])
        # the plant: the finger's actual motion relative to the object, in L_f
        d0, d1, d2 = wf0 - w_o0, wf1 - w_o1, wf2 - w_o2
        s0, s1, s2 = _cross(wf0, wf1, wf2, c0 - e0, c1 - e1, c2 - e2)
        b0, b1, b2 = _cross(w_o0, w_o1, w_o2, c0 - position[0], c1 - position[1], c2 - position[2])
        slip0, slip1, slip2 = vf0 + s0 - v_o0 - b0, vf1 + s1 - v_o1 - b1, vf2 + s2 - v_o2 - b2
        v0 = ax0 * slip0 + ax1 * slip1 + ax2 * slip2
        v1 = ay0 * slip0 + ay1 * slip1 + ay2 * slip2
        w0 = ax0 * d0 + ax1 * d1 + ax2 * d2
        w1 = ay0 * d0 + ay1 * d1 + ay2 * d2
        w2 = az0 * d0 + az1 * d1 + az2 * d2
        rho0, rho1 = -w1, w0
        finger0 = inverse_kappa * (rho0 - inverse_R * v0)  # M_f alpha_f_dot
        finger1 = inverse_kappa * (rho1 - inverse_R * v1)
        k0 = inverse_kappa * (rho0 + v0 / r)
        k1 = inverse_kappa * (rho1 + v1 / r)
        object0 = c * k0 - s * k1  # M_o alpha_o_dot
        object1 = -s * k0 - c * k1
        uf = state[i, S_FINGER]
        cf, sf = math.cos(uf), math.sin(uf)
        twisting = (-sf / (r * cf)) * finger1 + (-su / (R * cu)) * object1
        rates[i, R_ANGULAR], rates[i, R_ANGULAR + 1], rates[i, R_ANGULAR + 2] = wf0, wf1, wf2
        rates[i, R_LINEAR], rates[i, R_LINEAR + 1], rates[i, R_LINEAR + 2] = vf0, vf1, vf2
        rates[i, R_OBJECT] = object0 / R
        rates[i, R_OBJECT + 1] = object1 / metric_v
        rates[i, R_FINGER] = finger0 / r
        rates[i, R_FINGER + 1] = finger1 / (-r * cf)
        rates[i, R_ANGLE] = w2 + twisting
        pz0, pz1, pz2 = push * az0, push * az1, push * az2
        rates[i, R_FORCE] = parameters[P_STIFFNESS] * (pz0 * az0 + pz1 * az1 + pz2 * az2)
        command[i, C_VELOCITY], command[i, C_VELOCITY + 1], command[i, C_VELOCITY + 2] = vf0 + pz0, vf1 + pz1, vf2 + pz2
        command[i, C_VELOCITY + 3], command[i, C_VELOCITY + 4], command[i, C_VELOCITY + 5] = wf0, wf1, wf2
        command[i, C_ROLLING], command[i, C_ROLLING + 1] = omega_x, omega_y
        command[i, C_POINT], command[i, C_POINT + 1], command[i, C_POINT + 2] = R * n0, R * n1, R * n2
    return 0, g3


@njit(cache=True)
def contact_residuals(state, parameters, rotation, position, out):
    """The (3, k) residuals (gap, ``|n_o + n_f|``, frame mismatch) of ``simulate.contact_residuals``."""
    k = state.shape[0]
    R = parameters[P_OBJECT_RADIUS]
    r = parameters[P_FINGER_RADIUS]
    obj = np.empty((3, 3))
    tip = np.empty((3, 3))
    for i in range(k):
        sphere_frame(R, state[i, S_OBJECT], state[i, S_OBJECT + 1], obj)
        sphere_frame(r, state[i, S_FINGER], state[i, S_FINGER + 1], tip)
        psi = state[i, S_ANGLE]
        c, s = math.cos(psi), math.sin(psi)
        gap = normal = frame = 0.0
        for row in range(3):
            contact = position[row]
            object_x = 0.0
            object_z = 0.0
            finger_point = state[i, S_POSITION + row]
            finger_x = 0.0
            finger_z = 0.0
            for j in range(3):
                contact += rotation[row, j] * R * obj[j, 2]
                object_x += rotation[row, j] * (c * obj[j, 0] - s * obj[j, 1])
                object_z -= rotation[row, j] * obj[j, 2]
                entry = state[i, S_ROTATION + 3 * row + j]
                finger_point += entry * r * tip[j, 2]
                finger_x += entry * tip[j, 0]
                finger_z += entry * tip[j, 2]
            gap += (contact - finger_point) ** 2
            normal += (object_z - finger_z) ** 2
            frame += (object_x - finger_x) ** 2
        out[0, i], out[1, i], out[2, i] = math.sqrt(gap), math.sqrt(normal), math.sqrt(frame)


@njit(cache=True)
def advance(base, rates, dt, out, work):
    """``out = base + dt * rates`` (the fingertip rotation by the exponential map); ``out`` may
    be ``base``. ``work`` is a (3, 3) scratch array."""
    k = base.shape[0]
    for i in range(k):
        rotation_exp(dt * rates[i, R_ANGULAR], dt * rates[i, R_ANGULAR + 1], dt * rates[i, R_ANGULAR + 2], work)
        old = (base[i, 0], base[i, 1], base[i, 2], base[i, 3], base[i, 4], base[i, 5], base[i, 6], base[i, 7],
               base[i, 8])  # S_ROTATION, row-major
        for row in range(3):
            for j in range(3):
                out[i, S_ROTATION + 3 * row + j] = (
                    work[row, 0] * old[j] + work[row, 1] * old[3 + j] + work[row, 2] * old[6 + j]
                )
        for j in range(3):
            out[i, S_POSITION + j] = base[i, S_POSITION + j] + dt * rates[i, R_LINEAR + j]
        for j in range(6):  # alpha_o, alpha_f, psi, force
            out[i, S_OBJECT + j] = base[i, S_OBJECT + j] + dt * rates[i, R_OBJECT + j]


@njit(cache=True)
def servo_loop(
    first, stop, steps, record_every, state, previous, memory, parameters, desired,
    times, positions, rotations, velocities, angular, turning,
    record_t, record_g3, record_position, record_rotation, record_object, record_finger, record_angle,
    record_velocity, record_rolling, record_force, record_point, record_residuals, error,
):
    """Steps ``first`` to ``stop - 1`` of the servo loop (``simulate.integrate``); step ``steps``
    only evaluates and records. ``state``, ``previous`` (the last rates, for Adams-Bashforth) and
    ``memory`` carry over between calls. Returns 0, or 1 with ``error`` filled (a pole)."""
    k = state.shape[0]
    dt = parameters[P_TIME_STEP]
    duration = times[len(times) - 1]
    heun = parameters[P_HEUN] != 0.0
    rates = np.empty((k, RATE_SIZE))
    second = np.empty((k, RATE_SIZE))
    increment = np.empty((k, RATE_SIZE))
    command = np.empty((k, COMMAND_SIZE))
    spare = np.empty((k, COMMAND_SIZE))
    stage = np.empty_like(state)
    frames = np.empty((k, 3, 3))
    rotation = np.empty((3, 3))
    position = np.empty(3)
    work = np.empty((3, 3))
    for step in range(first, stop):
        t = step * dt
        segment = segment_of(times, min(t + 0.5 * dt, duration))
        error[0] = step
        object_pose(times, positions, rotations, velocities, angular, turning, segment, t, rotation, position, work)
        status, g3 = servo_rates(state, parameters, desired, rotation, position, velocities[segment],
                                 angular[segment], rates, command, frames, error)
        if status:
            return status
        if step % record_every == 0 or step == steps:
            row = memory[1]
            record_t[row] = t
            record_g3[row] = g3
            for i in range(3):
                record_position[row, i] = position[i]
                for j in range(3):
                    record_rotation[row, i, j] = rotation[i, j]
            for i in range(k):
                for j in range(2):
                    record_object[row, i, j] = state[i, S_OBJECT + j]
                    record_finger[row, i, j] = state[i, S_FINGER + j]
                    record_rolling[row, i, j] = command[i, C_ROLLING + j]
                for j in range(6):
                    record_velocity[row, i, j] = command[i, C_VELOCITY + j]
                for j in range(3):
                    record_point[row, i, j] = command[i, C_POINT + j]
                record_angle[row, i] = state[i, S_ANGLE]
                record_force[row, i] = state[i, S_FORCE]
            contact_residuals(state, parameters, rotation, position, record_residuals[row])
            memory[1] = row + 1
        if step == steps:
            break
        if heun or memory[0] < 0 or segment != memory[0]:
            advance(state, rates, dt, stage, work)
            object_pose(times, positions, rotations, velocities, angular, turning, segment, t + dt, rotation,
                        position, work)
            status, _ = servo_rates(stage, parameters, desired, rotation, position, velocities[segment],
                                    angular[segment], second, spare, frames, error)
            if status:
                return status
            for i in range(k):
                for j in range(RATE_SIZE):
                    increment[i, j] = 0.5 * (rates[i, j] + second[i, j])
        else:
            for i in range(k):
                for j in range(RATE_SIZE):
                    increment[i, j] = 1.5 * rates[i, j] - 0.5 * previous[i, j]
        advance(state, increment, dt, state, work)
        for i in range(k):
            for j in range(RATE_SIZE):
                previous[i, j] = rates[i, j]
        memory[0] = segment
    return 0
