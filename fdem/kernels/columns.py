"""The layout of every array the kernels and the solver share: one name per column and
one integer constant per name.

The kernels index with the constants (numba folds them at compile time); Python code
does the same, never by searching a tuple of names. Each tuple lists the columns in
order, for tables and tests that address them by name.
"""

__all__ = ["CLOCK_COLUMNS", "ENERGY_COLUMNS", "LAW_COLUMNS", "N_LAW", "N_PAIR", "N_STATE",
           "PAIR_COLUMNS", "PLATEN_COLUMNS", "STATE_COLUMNS"]

#: The clock: what the step driver carries from one chunk of steps to the next.
CLOCK_COLUMNS = ("time", "external_work", "force_top", "force_bottom", "y_top",
                 "fragment_created", "fragment_depth", "fragment_sliding", "impulse_top",
                 "impulse_bottom")
(TIME, WORK, FORCE_TOP, FORCE_BOTTOM, Y_TOP, FRAGMENT_CREATED, FRAGMENT_DEPTH,
 FRAGMENT_SLIDING, IMPULSE_TOP, IMPULSE_BOTTOM) = range(10)

#: The energy account :func:`fdem.kernels.step.energies` returns, in order.
ENERGY_COLUMNS = ("kinetic", "kinetic_shadow", "strain", "cohesive_elastic", "fracture_I",
                  "fracture_II",
                  "damping", "contact", "friction", "min_jacobian", "max_penetration",
                  "n_failed", "max_damage", "contact_half_width_top",
                  "contact_half_width_bottom", "fragment_contact", "failed_overlap",
                  "failed_slip", "fragment_friction")

#: The state of a cohesive element (one row per element).
STATE_COLUMNS = ("onset", "dn0", "ds0", "dn_max", "ds_max", "damage", "G_I", "G_II",
                 "Y_I", "Y_II", "failed", "slip_a", "slip_b", "W_f")
(ONSET, DN0, DS0, DN_MAX, DS_MAX, DAMAGE, G_I, G_II, Y_I, Y_II, FAILED, SLIP_A, SLIP_B,
 W_F) = range(14)
N_STATE = 14

#: The cohesive law's constants (:func:`fdem.kernels.law.law_array`).
LAW_COLUMNS = ("kn", "ks", "tn0", "ts0", "dnf", "dsf", "GIc", "GIIc", "power", "effective",
               "kn_tn0", "ks_ts0", "edge_window_0", "edge_window_1", "friction",
               "corner_window_0", "corner_window_1", "mu_kn_ts0")
(KN, KS, TN0, TS0, DNF, DSF, GIC, GIIC, POWER, EFFECTIVE, KN_TN0, KS_TS0, FADE0, FADE1,
 FRICTION, CORNER0, CORNER1, MU_KN_TS0) = range(18)
N_LAW = 18

#: The platens' parameters.
PLATEN_COLUMNS = ("y_bottom", "y_top0", "speed", "kp", "kt", "mu", "jaw_radius", "x_centre",
                  "half_width")
Y_BOTTOM, Y_TOP0, SPEED, KP, KT, MU, JAW_RADIUS, X_CENTRE, HALF_WIDTH = range(9)

#: The state of a fragment-contact pair: the tensions of its contactor's three face
#: springs (edge 0, 1, 2 of the target), their stiffnesses, and the offset Phi_0 of its
#: potential (:mod:`fdem.kernels.fragment_contact`).
PAIR_COLUMNS = ("tension_0", "tension_1", "tension_2", "stiffness_0", "stiffness_1",
                "stiffness_2", "offset")
TENSION0, STIFFNESS0, OFFSET = 0, 3, 6
N_PAIR = 7

for _names, _count in ((CLOCK_COLUMNS, IMPULSE_BOTTOM + 1), (STATE_COLUMNS, N_STATE),
                       (LAW_COLUMNS, N_LAW), (PLATEN_COLUMNS, HALF_WIDTH + 1),
                       (PAIR_COLUMNS, N_PAIR)):
    assert len(_names) == _count, _names  # a column added to one list and not the other
