# Properties of the altitude-aware (3-D) policy with a vertical box. A box gives tau_s
# directly, or the relative altitude h_m (intruder minus ownship, m, up) and both vertical
# rates (m/s, up), from which acas-verify derives the tau interval the network sees
# (core/vertical.py). Beyond the policy's vertical horizon (tau > tau_max_s) the decision
# rule gives COC whatever the network says, and the verdict says so. Properties without a
# vertical box (the other files) are about co-altitude traffic (tau 0). A 2-D policy has no
# tau: run these on the 3-D policies only.
properties:
  - name: vertically_separated_diverging
    description: Intruder 100-300 m above, the ownship level or descending and the intruder level or climbing; COC over every horizontal geometry and mode.
    box: {h_m: [100, 300], vz_own_mps: [-3, 0], vz_int_mps: [0, 3]}
    claim: {advisory_in: [COC]}
  - name: vertically_separated_diverging_below
    description: The mirror case below, the intruder 100-300 m below and descending or level; COC.
    box: {h_m: [-300, -100], vz_own_mps: [0, 3], vz_int_mps: [-3, 0]}
    claim: {advisory_in: [COC]}
  - name: slow_vertical_closure_far_behind
    description: A vertical conflict 30-40 s away, the intruder behind and slower on about the same heading; COC.
    box: {tau_s: [30, 40], range_m: [1500, 3000], theta_deg: [135, 225], psi_deg: [-30, 30], v_own_mps: [17, 20], v_int_mps: [10, 12]}
    modes: [COC/none]
    claim: {advisory_in: [COC]}
  - name: head_on_close_vertical_conflict_now
    description: phi3's head-on (457-549 m ahead, closing fast) with the intruder within 30 m vertically or about to be (tau 0-2 s); the policy alerts.
    box: {tau_s: [0, 2], range_m: [457, 549], theta_deg: [-3.44, 3.44], psi_deg: [177.6, 180], v_own_mps: [18, 20], v_int_mps: [18, 20]}
    modes: [COC/none]
    claim: {advisory_not_in: [COC]}
