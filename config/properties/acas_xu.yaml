# ACAS Xu's properties phi1-phi10 (Katz et al., "Reluplex", CAV 2017, appendix) adapted to
# this project's state space and advisories. How each was adapted is in `adapted_from`.
#
# Common rules of the adaptation:
# - ACAS Xu's score is a cost (lowest wins); here Q is a value (highest wins), so "COC has
#   the minimal score" reads "the advisory is COC" and "the score of COC is not minimal"
#   reads "the advisory is not COC".
# - Ranges: ACAS Xu's near ranges (hundreds to thousands of feet) are converted to metres
#   as they are; its far ranges (beyond this model's 3000 m) keep their fraction of ACAS
#   Xu's 60,760 ft maximum, scaled to 3000 m.
# - Speeds keep their fraction of ACAS Xu's intervals (own 100-1200 ft/s, intruder 0-1200
#   ft/s) mapped onto this model's 10-20 m/s.
# - Angles: ACAS Xu's radians are given in degrees; the bearing and heading conventions are
#   the same (counter-clockwise positive, theta from the ownship heading).
# - Previous advisory: ACAS Xu's network N(x, y) with x the previous advisory (1 COC,
#   2 weak left, 3 weak right, 4 strong left, 5 strong right) maps to the mode in force
#   (COC/none, LEFT_10, RIGHT_10, LEFT_20, RIGHT_20); "all networks" maps to every mode.
#   A memoryless (paper) policy has no mode: the property applies once.
# - ACAS Xu's vertical dimension (tau) does not exist here; phi7 and phi8's "large vertical
#   separation" becomes "intruder beyond the alerting range".
properties:
  - name: phi1
    description: Distant intruder, much slower than the ownship; the value of COC stays high (little expected loss).
    adapted_from: "phi1: rho >= 55947.7 ft (92% of max -> 2763 m), v_own >= 1145 ft/s (-> 19.5 m/s), v_int <= 60 ft/s (-> 10.5 m/s); 'COC score <= 1500' becomes Q(COC) >= -0.05 (5% of the separation weight)."
    box: {range_m: [2763, 3000], v_own_mps: [19.5, 20], v_int_mps: [10, 10.5]}
    claim: {q_at_least: {a: COC, value: -0.05}}
  - name: phi2
    description: Distant intruder, much slower than the ownship; COC is never the worst advisory.
    adapted_from: "phi2: box of phi1; 'the score of COC is never maximal' becomes 'Q(COC) is never the lowest'."
    box: {range_m: [2763, 3000], v_own_mps: [19.5, 20], v_int_mps: [10, 10.5]}
    claim: {q_not_lowest: COC}
  - name: phi3
    description: Intruder directly ahead, head-on, close; the policy alerts.
    adapted_from: "phi3: rho 1500-1800 ft (-> 457-549 m), |theta| <= 0.06 rad (3.44 deg), psi >= 3.10 rad (177.6 deg), v_own >= 980 ft/s (-> 18 m/s), v_int >= 960 ft/s (-> 18 m/s); COC not minimal -> advisory not COC."
    box: {range_m: [457, 549], theta_deg: [-3.44, 3.44], psi_deg: [177.6, 180], v_own_mps: [18, 20], v_int_mps: [18, 20]}
    claim: {advisory_not_in: [COC]}
  - name: phi4
    description: Intruder directly ahead, same heading, slower than the ownship (overtaking), close; the policy alerts.
    adapted_from: "phi4: rho 1500-1800 ft (-> 457-549 m), |theta| <= 3.44 deg, psi = 0, v_own >= 1000 ft/s (-> 18.2 m/s), v_int 700-800 ft/s (-> 15.8-16.7 m/s); advisory not COC."
    box: {range_m: [457, 549], theta_deg: [-3.44, 3.44], psi_deg: [0, 0], v_own_mps: [18.2, 20], v_int_mps: [15.8, 16.7]}
    claim: {advisory_not_in: [COC]}
  - name: phi5
    description: Intruder near and approaching from the left, no advisory in force; the policy advises a strong right turn.
    adapted_from: "phi5 (N1,1, previous COC): rho 250-400 ft (-> 76-122 m), theta 0.2-0.4 rad (11.5-22.9 deg), psi -pi to -pi+0.005 rad (-180 to -179.71 deg), v_own 100-400 ft/s (-> 10-12.7 m/s), v_int 0-400 ft/s (-> 10-13.3 m/s); strong right -> RIGHT_20."
    box: {range_m: [76, 122], theta_deg: [11.5, 22.9], psi_deg: [-180, -179.71], v_own_mps: [10, 12.7], v_int_mps: [10, 13.3]}
    modes: [COC/none]
    claim: {advisory_in: [RIGHT_20]}
  - name: phi6
    description: Intruder sufficiently far away, abeam or behind, heading opposite; COC.
    adapted_from: "phi6: rho 12000-62000 ft would start at 20% of the range (600 m), inside this model's alerting distances (r_min 500 m); the outer 40% (1800-3000 m) is used. theta 0.7-pi rad either side (40.1-180 deg), psi -pi to -pi+0.005 rad, all speeds; COC."
    box: {range_m: [1800, 3000], theta_deg: [40.1, 319.9], psi_deg: [-180, -179.71]}
    claim: {advisory_in: [COC]}
  - name: phi7
    description: Intruder beyond the alerting range, any geometry and speeds; never a strong turn.
    adapted_from: "phi7 (N1,9, large vertical separation): no vertical dimension here; 'large vertical separation' becomes range 2500-3000 m (beyond 5 r_min); never strong left or strong right -> never LEFT_20 or RIGHT_20."
    box: {range_m: [2500, 3000]}
    modes: [COC/none]
    claim: {advisory_not_in: [LEFT_20, RIGHT_20]}
  - name: phi8
    description: Intruder behind-right, same heading, beyond the alerting range, weak left in force; the policy keeps weak left or clears.
    adapted_from: "phi8 (N2,9, previous weak left, large vertical separation): range 2500-3000 m for the vertical separation, theta -pi to -0.75 pi (-180 to -135 deg), psi +-0.1 rad (5.73 deg), v 600-1200 ft/s (-> own 14.5-20, intruder 15-20 m/s); advisory LEFT_10 or COC."
    box: {range_m: [2500, 3000], theta_deg: [-180, -135], psi_deg: [-5.73, 5.73], v_own_mps: [14.5, 20], v_int_mps: [15, 20]}
    modes: [LEFT_10]
    claim: {advisory_in: [LEFT_10, COC]}
  - name: phi9
    description: Weak right in force, intruder ahead-right head-on within about 2 km; the policy advises a strong left turn.
    adapted_from: "phi9 (N3,3, previous weak right): rho 2000-7000 ft (-> 610-2134 m), theta -0.4 to -0.14 rad (-22.9 to -8.0 deg), psi -pi to -pi+0.01 rad (-180 to -179.43 deg), v_own 100-150 ft/s (-> 10-10.5 m/s), v_int 0-150 ft/s (-> 10-11.25 m/s); strong left -> LEFT_20."
    box: {range_m: [610, 2134], theta_deg: [-22.9, -8.0], psi_deg: [-180, -179.43], v_own_mps: [10, 10.5], v_int_mps: [10, 11.25]}
    modes: [RIGHT_10]
    claim: {advisory_in: [LEFT_20]}
  - name: phi10
    description: Far-away intruder on the left, heading opposite, strong left in force; COC.
    adapted_from: "phi10 (N4,5, previous strong left): rho 36000-60760 ft (59-100% -> 1778-3000 m), theta 0.7-pi rad (40.1-180 deg), psi -pi to -pi+0.01 rad, v_own 900-1200 ft/s (-> 17.3-20 m/s), v_int 600-1200 ft/s (-> 15-20 m/s); COC."
    box: {range_m: [1778, 3000], theta_deg: [40.1, 180], psi_deg: [-180, -179.43], v_own_mps: [17.3, 20], v_int_mps: [15, 20]}
    modes: [LEFT_20]
    claim: {advisory_in: [COC]}
