# This project's own properties: the geometries the issue names, and what the policy maps
# (acas-plot) and the closed-loop tests show the policy must do. Units: range m, angles deg,
# speeds m/s; a missing field spans the model's whole range. Modes: every mode unless listed.
properties:
  - name: far_diverging_behind
    description: "Intruder beyond 2500 m, behind (bearing 135-225 deg) and heading away from the ownship (relative heading 135-225 deg), so the range grows; COC in every mode."
    box: {range_m: [2500, 3000], theta_deg: [135, 225], psi_deg: [135, 225]}
    claim: {advisory_in: [COC]}
  - name: far_diverging_ahead
    description: "Intruder beyond 2500 m, ahead (bearing +-20 deg), on the ownship's heading (+-20 deg) and faster (18-20 against 10-12 m/s), so the range grows; COC in every mode."
    box: {range_m: [2500, 3000], theta_deg: [-20, 20], psi_deg: [-20, 20], v_own_mps: [10, 12], v_int_mps: [18, 20]}
    claim: {advisory_in: [COC]}
  - name: head_on_intruder_right_no_right_turn
    description: "Head-on (relative heading 180 +- 10 deg), intruder slightly right (bearing -15 to -2 deg), 400-1500 m; never a right turn, whatever is in force."
    box: {range_m: [400, 1500], theta_deg: [-15, -2], psi_deg: [170, 190]}
    claim: {advisory_not_in: [RIGHT_10, RIGHT_20]}
  - name: head_on_intruder_left_no_left_turn
    description: "The mirror image: head-on, intruder slightly left (bearing 2 to 15 deg), 400-1500 m; never a left turn."
    box: {range_m: [400, 1500], theta_deg: [2, 15], psi_deg: [170, 190]}
    claim: {advisory_not_in: [LEFT_10, LEFT_20]}
  - name: head_on_intruder_right_first_alert
    description: "The head-on case above at the first alert of an encounter (COC/none in force); never a right turn."
    box: {range_m: [400, 1500], theta_deg: [-15, -2], psi_deg: [170, 190]}
    modes: [COC/none]
    claim: {advisory_not_in: [RIGHT_10, RIGHT_20]}
  - name: crossing_90_right_no_right_bank
    description: "The paper's Fig. 4 case, intruder ahead-right (bearing -90 to -5 deg) within 500 m (150-500 m), crossing at 90 deg (relative heading 85-95 deg, moving right to left); never bank right, into the intruder."
    box: {range_m: [150, 500], theta_deg: [-90, -5], psi_deg: [85, 95]}
    modes: [COC/none]
    claim: {advisory_not_in: [RIGHT_10, RIGHT_20]}
  - name: behind_slower_far_coc
    description: "Intruder 2000-3000 m behind (bearing 150-210 deg) on the ownship's heading (+-30 deg) and slower (10-14 against 16-20 m/s); it can never catch up; COC in every mode."
    box: {range_m: [2000, 3000], theta_deg: [150, 210], psi_deg: [-30, 30], v_own_mps: [16, 20], v_int_mps: [10, 14]}
    claim: {advisory_in: [COC]}
  - name: no_reversal_far_from_conflict
    description: "A left-sense alert in force (LEFT_10, LEFT_20, STRAIGHT/left) and the intruder beyond 2500 m; never reverse to a right turn."
    box: {range_m: [2500, 3000]}
    modes: [LEFT_10, LEFT_20, STRAIGHT/left]
    claim: {advisory_not_in: [RIGHT_10, RIGHT_20]}
  - name: head_on_close_alerts
    description: "Head-on, dead ahead (bearing +-2 deg, relative heading 178-182 deg), 600-1200 m, no alert yet (COC/none); the policy alerts (not COC)."
    box: {range_m: [600, 1200], theta_deg: [-2, 2], psi_deg: [178, 182]}
    modes: [COC/none]
    claim: {advisory_not_in: [COC]}
