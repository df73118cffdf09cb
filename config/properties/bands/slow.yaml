# Properties of the slow band table (score_table_coherent_slow.npz: intruders 0-10 m/s), issue 26.
#   acas-verify acas_dqn_ros/acas_dqn_ros/weights/score_table_coherent_slow.npz --properties config/properties/bands/slow.yaml
properties:
  - name: hover_far_off_track_coc
    description: "A hovering drone (0-1 m/s) 1500-3000 m to the side (bearing 60-120 deg left), co-altitude, the ownship at 8-30 m/s, no alert in force: COC."
    box: {range_m: [1500, 3000], theta_deg: [60, 120], v_own_mps: [8, 30], v_int_mps: [0, 1]}
    modes: [COC/none]
    claim: {advisory_in: [COC]}
  - name: hover_in_path_alerts
    description: "A hovering drone (0-1 m/s) dead ahead (bearing +-2 deg), co-altitude, 300-450 m away (10-56 s at the ownship's 8-30 m/s), no alert in force: the advisory is an alert."
    box: {range_m: [300, 450], theta_deg: [-2, 2], v_own_mps: [8, 30], v_int_mps: [0, 1]}
    modes: [COC/none]
    claim: {advisory_not_in: [COC]}
