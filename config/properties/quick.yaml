# The quick set CI runs on the shipped network (tests/trainer/test_verify.py): a few
# seconds, one proof over every mode and one property with a known counterexample.
properties:
  - name: quick_far_diverging_ahead
    description: "Intruder beyond 2500 m ahead (+-20 deg) on the ownship's heading (+-20 deg) and faster (18-20 against 10-12 m/s): COC in every mode."
    box: {range_m: [2500, 3000], theta_deg: [-20, 20], psi_deg: [-20, 20], v_own_mps: [10, 12], v_int_mps: [18, 20]}
    claim: {advisory_in: [COC]}
  - name: quick_phi9
    description: "ACAS Xu phi9 as in acas_xu.yaml: weak right in force, intruder ahead-right head-on within 2 km: strong left."
    box: {range_m: [610, 2134], theta_deg: [-22.9, -8.0], psi_deg: [-180, -179.43], v_own_mps: [10, 10.5], v_int_mps: [10, 11.25]}
    modes: [RIGHT_10]
    claim: {advisory_in: [LEFT_20]}
  - name: quick_far_no_strong_turn_small
    description: "phi7 on a slice: intruder 2900-3000 m ahead-left (0-45 deg), any heading, no alert in force: never a strong turn."
    box: {range_m: [2900, 3000], theta_deg: [0, 45]}
    modes: [COC/none]
    claim: {advisory_not_in: [LEFT_20, RIGHT_20]}
