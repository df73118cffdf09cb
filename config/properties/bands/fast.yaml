# Properties of the fast band table (score_table_coherent_fast.npz: intruders 20-80 m/s), issue 26.
#   acas-verify acas_dqn_ros/acas_dqn_ros/weights/score_table_coherent_fast.npz --properties config/properties/bands/fast.yaml
properties:
  - name: manned_head_on_alerts
    description: "A light aircraft (60-80 m/s) head-on (bearing +-3 deg, heading within 3 deg of reciprocal), co-altitude, 1000-1600 m ahead (9-24 s from contact), the ownship at 8-30 m/s, no alert in force: the advisory is an alert. (Over 1200-2000 m it fails: at 1993 m, bearing -2.4 deg, 67.5 against 17.5 m/s, COC beats LEFT_20 by 0.0004: the table alerts 25-32 s out head-on, later off the nose.)"
    box: {range_m: [1000, 1600], theta_deg: [-3, 3], psi_deg: [177, 183], v_own_mps: [8, 30], v_int_mps: [60, 80]}
    modes: [COC/none]
    claim: {advisory_not_in: [COC]}
  - name: manned_far_behind_diverging_coc
    description: "A light aircraft 3-6 km behind (bearing 170-190 deg) flying away (its heading within 30 deg of the ownship's reciprocal: flying away from it), the ownship at 8-30 m/s, no alert in force: COC."
    box: {range_m: [3000, 6000], theta_deg: [170, 190], psi_deg: [150, 210], v_own_mps: [8, 30], v_int_mps: [30, 80]}
    modes: [COC/none]
    claim: {advisory_in: [COC]}
