"""The reference platen contact, fragment contact between two triangles with its
friction, and the fragments of a mesh by flood fill (see the package docstring)."""

from __future__ import annotations

import math

import numpy as np

from fdem.kernels.columns import (
    CORNER0,
    CORNER1,
    FADE0,
    FADE1,
    HALF_WIDTH,
    JAW_RADIUS,
    KP,
    KT,
    MU,
    SPEED,
    X_CENTRE,
    Y_BOTTOM,
)

from .elements import beyond, handover


def _platen_gap(point, side, surface, platen):
    """(penetration, direction of the force on the node) for platen ``side`` (0 bottom)."""
    radius = float(platen[JAW_RADIUS])
    if radius <= 0.0:
        # a block: pushed out through the nearer of its face and its side
        across = point[0] - float(platen[X_CENTRE])
        to_side = float(platen[HALF_WIDTH]) - abs(across)
        if to_side < 0.0:
            return -1.0, (0.0, 0.0)  # beyond the platens' edges
        to_face, normal = ((surface - point[1], (0.0, 1.0)) if side == 0
                           else (point[1] - surface, (0.0, -1.0)))
        if to_face > to_side:
            return to_side, (1.0 if across > 0.0 else -1.0, 0.0)
        return to_face, normal
    centre = (float(platen[X_CENTRE]), surface + radius if side == 0 else surface - radius)
    inside_half = point[1] < centre[1] if side == 0 else point[1] > centre[1]
    if not inside_half:
        return -1.0, (0.0, 0.0)
    offset = (point[0] - centre[0], point[1] - centre[1])
    distance = math.hypot(*offset)
    return distance - radius, (-offset[0] / distance, -offset[1] / distance)


def platen_contact(x, v_half, dt, y_top, contact_nodes, contact_weights, platen,
                   friction_state, friction_work, offsets=None):
    """Platen contact forces on every contact node.

    Returns ``(forces (nc, 2), force_top, force_bottom, friction_state, friction_work)``
    with new copies of the two friction arrays. The platen forces are the vertical
    components of what each platen exerts (normal and friction), positive in compression.
    """
    kp, kt, mu = float(platen[KP]), float(platen[KT]), float(platen[MU])
    y_bottom = float(platen[Y_BOTTOM])
    jaws = float(platen[JAW_RADIUS]) > 0.0
    nc = len(contact_nodes)
    forces = np.zeros((nc, 2))
    springs = np.array(friction_state, dtype=np.float64, copy=True)
    work = np.array(friction_work, dtype=np.float64, copy=True)
    totals = {"top": 0.0, "bottom": 0.0}
    for j in range(nc):
        node = int(contact_nodes[j])
        w = float(contact_weights[j])
        point = (float(x[node][0]), float(x[node][1]))
        for side, name, surface in ((0, "bottom", y_bottom), (1, "top", y_top)):
            penetration, direction = _platen_gap(point, side, surface, platen)
            # a contact's offset: its spring acts on the penetration beyond it
            if offsets is not None:
                penetration -= float(offsets[j][side])
            if penetration <= 0.0:
                if mu > 0.0:
                    springs[j, side] = 0.0  # out of contact: the spring is released
                continue
            normal = kp * w * penetration
            on_node = [direction[0] * normal, direction[1] * normal]
            if mu > 0.0 and not jaws and direction[0] != 0.0:
                # a block's side is frictionless: the spring lets go, dissipating what
                # it held
                work[j] += 0.5 * float(springs[j, side]) ** 2 / (kt * w)
                springs[j, side] = 0.0
            elif mu > 0.0:
                # the platen's velocity: the top one moves down, neither moves sideways
                platen_velocity = (0.0, -float(platen[SPEED]) if side == 1 else 0.0)
                relative = [float(v_half[node][d]) - platen_velocity[d] for d in range(2)]
                # the direction the spring acts along: x on a flat platen, the arc's
                # tangent (normal turned by +90 degrees) on a jaw
                tangent = (-direction[1], direction[0]) if jaws else (1.0, 0.0)
                slip = (relative[0] * tangent[0] + relative[1] * tangent[1]) * dt
                stiffness = kt * w
                trial = float(springs[j, side]) - stiffness * slip
                cap = mu * normal
                if abs(trial) > cap:
                    plastic_slip = (abs(trial) - cap) / stiffness
                    work[j] += cap * plastic_slip
                    trial = math.copysign(cap, trial)
                springs[j, side] = trial
                on_node[0] += trial * tangent[0]
                on_node[1] += trial * tangent[1]
            forces[j, 0] += on_node[0]
            forces[j, 1] += on_node[1]
            # the force the platen exerts on the particle, along its push (+y bottom)
            totals[name] += on_node[1] if side == 0 else -on_node[1]
    return forces, totals["top"], totals["bottom"], springs, work


def platen_energy(x, y_top, contact_nodes, contact_weights, platen, friction_state,
                  offsets=None):
    """``(stored energy of the springs, deepest penetration, contact half-widths top and
    bottom)``; a contact's spring holds the penetration beyond its offset."""
    kp, kt = float(platen[KP]), float(platen[KT])
    energy = 0.0
    deepest = 0.0
    half = [0.0, 0.0]  # bottom, top
    for j in range(len(contact_nodes)):
        node = int(contact_nodes[j])
        w = float(contact_weights[j])
        point = (float(x[node][0]), float(x[node][1]))
        for side, surface in ((0, float(platen[Y_BOTTOM])), (1, y_top)):
            penetration, _ = _platen_gap(point, side, surface, platen)
            deepest = max(deepest, penetration)
            if offsets is not None:
                penetration -= float(offsets[j][side])
            if penetration > 0.0:
                energy += 0.5 * kp * w * penetration ** 2
                half[side] = max(half[side], abs(point[0] - float(platen[X_CENTRE])))
        if kt > 0.0:
            for side in range(2):
                energy += 0.5 * float(friction_state[j][side]) ** 2 / (kt * w)
    return energy, deepest, half[1], half[0]


def _clip_left(polygon, a, b):
    """Part of a convex polygon on the left of the line a -> b (Sutherland-Hodgman)."""
    def side(p):
        return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])

    out = []
    for i in range(len(polygon)):
        p, q = polygon[i], polygon[(i + 1) % len(polygon)]
        sp, sq = side(p), side(q)
        if sp >= 0:
            out.append(p)
        if sp * sq < 0:
            out.append(p + sp / (sp - sq) * (q - p))
    return out


def overlap_energy(contactor, target):
    """integral over (contactor & target) of Munjiza's potential 3 min(lambda) of the
    target: on each of its sub-triangles (edge, centroid) the potential is linear, so the
    integral over the clipped polygon is its area times the potential at its centroid."""
    target = np.asarray(target, dtype=float)
    centroid = target.mean(axis=0)
    a, b, c = target
    area2 = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
    total = 0.0
    for j in range(3):
        sub = [target[j], target[(j + 1) % 3], centroid]
        polygon = [np.asarray(p, dtype=float) for p in contactor]
        for m in range(3):
            if len(polygon) < 3:
                break
            polygon = _clip_left(polygon, sub[m], sub[(m + 1) % 3])
        if len(polygon) < 3:
            continue
        poly = np.array(polygon)
        x, y = poly[:, 0], poly[:, 1]
        cross = x * np.roll(y, -1) - np.roll(x, -1) * y
        area = 0.5 * cross.sum()
        cx = ((x + np.roll(x, -1)) * cross).sum() / (6 * area)
        cy = ((y + np.roll(y, -1)) * cross).sum() / (6 * area)
        p, q = target[j], target[(j + 1) % 3]
        lam = ((p[0] - cx) * (q[1] - cy) - (q[0] - cx) * (p[1] - cy)) / area2
        total += area * 3.0 * lam
    return float(total)


def vertex_distances(point, target):
    """Distances of ``point`` from the three edge lines of ``target`` (its foot on each
    line by projection), or None if it is not inside."""
    target = np.asarray(target, dtype=float)
    a, b, c = target
    l23 = np.linalg.solve(np.column_stack([b - a, c - a]), np.asarray(point, float) - a)
    if min(1.0 - l23.sum(), *l23) <= 0.0:
        return None
    distances = []
    for j in range(3):
        p, q = target[j], target[(j + 1) % 3]
        foot = p + (point - p) @ (q - p) / ((q - p) @ (q - p)) * (q - p)
        distances.append(float(np.hypot(*(point - foot))))
    return np.array(distances)


def vertex_energy(contactor, target):
    """sum over the contactor's corners inside the target of d^2 / 2, with d the harmonic
    sum 1 / (sum_j 1 / d_j) of the corner's distances from the target's edge lines."""
    total = 0.0
    for point in np.asarray(contactor, dtype=float):
        distances = vertex_distances(point, target)
        if distances is not None:
            total += 0.5 / (1.0 / distances).sum() ** 2
    return total


def pair_energy(x, triangles, corners, c, t, law, contact_stiffness, offset=np.inf):
    """``W Phi + (1 - W) B(Phi)`` of the pair (contactor c, target t), with
    ``Phi = k_t U + k_v V`` and ``Phi_0`` its ``offset`` (:func:`beyond`)."""
    weight = pair_weight(x, triangles, corners, c, t, float(law[FADE0]), float(law[FADE1]),
                         float(law[CORNER0]), float(law[CORNER1]))
    potential = (float(contact_stiffness[t][0]) * overlap_energy(x[triangles[c]], x[triangles[t]])
                 + float(contact_stiffness[t][1]) * vertex_energy(x[triangles[c]],
                                                                  x[triangles[t]]))
    return weight * potential + (1.0 - weight) * beyond(potential, offset)


def pair_weight(x, triangles, corners, c, t, s0, s1, c0=None, c1=None):
    """Handover weight of a contact pair: by the largest distance between the copies of
    a corner the two triangles share (1 if they share none), over ``(s0, s1)`` if they
    share an edge, over ``(c0, c1)`` (default the same) if one corner only."""
    distances = [float(np.hypot(*(x[triangles[t][u]] - x[triangles[c][w]])))
                 for u in range(3) for w in range(3) if corners[t][u] == corners[c][w]]
    if not distances:
        return 1.0
    if len(distances) == 1 and c0 is not None:
        s0, s1 = c0, c1
    return handover(max(distances), s0, s1)[0]


def flood_fill(mesh, failed):
    """Fragment label per triangle: breadth-first search over intact cohesive elements."""
    from collections import deque

    neighbours = [[] for _ in range(mesh.n_triangles)]
    for (a, b), broken in zip(mesh.cohesive_triangles, failed, strict=True):
        if not broken:
            neighbours[a].append(b)
            neighbours[b].append(a)
    labels = np.full(mesh.n_triangles, -1)
    current = 0
    for start in range(mesh.n_triangles):
        if labels[start] >= 0:
            continue
        labels[start] = current
        queue = deque([start])
        while queue:
            t = queue.popleft()
            for u in neighbours[t]:
                if labels[u] < 0:
                    labels[u] = current
                    queue.append(u)
        current += 1
    return labels


def same_partition(a, b):
    """True if two labellings split the triangles into the same parts (names aside)."""
    pairs = set(zip(a.tolist(), b.tolist(), strict=True))
    return len(pairs) == len(set(a.tolist())) == len(set(b.tolist()))


def pair_friction(x, v, dt, mu, k, contactor, target, springs, face_integrals):
    """Friction of contactor triangle ``contactor`` in ``target`` (node triples), face by
    face, from the integrals ``face_integrals(p1, p2, corners)`` -> ``(I_1, I_2, J_1, J_2,
    J_3, depth)``: the face's normal force ``F_n = k L (I_1 + I_2)`` acts at points its
    nodes carry with weights ``I_a / sum I`` and the target's with ``J_j / sum I``; their
    sliding ``v_t dt`` along the face loads its spring ``T + k_s v_t dt``, ``k_s = F_n /
    depth``, kept within ``mu F_n``; ``-T e`` acts on the contactor, ``T e`` on the target.
    The return dissipates the cap times the slip it cancels; a face out of the target
    drops its spring, and the energy ``T^2 / (2 k_s)`` it held is dissipated.

    ``springs`` is (6,): the three tensions, then the three stiffnesses. Returns the forces
    (n, 2), the new springs (6,) (0 for a face out of the target) and the dissipation.
    """
    force = np.zeros((len(x), 2))
    new = [0.0] * 6
    dissipated = 0.0
    corners = np.array([x[i] for i in target], dtype=float)
    for e in range(3):
        a, b = int(contactor[e]), int(contactor[(e + 1) % 3])
        p1, p2 = np.asarray(x[a], dtype=float), np.asarray(x[b], dtype=float)
        *integrals, depth = face_integrals(p1, p2, corners)
        total = integrals[0] + integrals[1]
        if depth <= 0.0 or total <= 0.0:
            if springs[3 + e] > 0:
                dissipated += 0.5 * float(springs[e]) ** 2 / float(springs[3 + e])
            continue
        length = float(np.linalg.norm(p2 - p1))
        direction = (p2 - p1) / length
        normal = k * length * total
        stiffness = normal / depth
        carriers = [(a, integrals[0] / total), (b, integrals[1] / total)]
        carriers += [(int(target[j]), -integrals[2 + j] / total) for j in range(3)]
        relative = sum(w * np.asarray(v[i], dtype=float) for i, w in carriers)
        trial = float(springs[e]) + stiffness * float(relative @ direction) * dt
        tension = max(-mu * normal, min(mu * normal, trial))  # the Coulomb cone
        dissipated += abs(tension) * (abs(trial) - abs(tension)) / stiffness
        new[e], new[3 + e] = tension, stiffness
        for i, w in carriers:
            force[i] -= w * tension * direction
    return force, np.array(new), dissipated
