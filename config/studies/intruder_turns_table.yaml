# Intruder models (issue: turning and equipped intruders): which intruder the coherent score
# table should believe in, and how pointed its separation penalty should be. The shipped
# coherent table's grid and Gauss-Hermite quadrature (3 ownship-bank x 3 intruder-bank points
# per mixture component), so each trial is the table the default would be; one seed (sigma
# points use none). Every trial's table is flown against every intruder model of the
# evaluator: straight, random turns at 5 and 10 deg, deliberate 15-deg turns, both equipped,
# on the same 20,000 conflicts and 20,000 benign encounters.
name: intruder_turns_table
description: "Coherent score table: the intruder's bank noise it is solved for x the NMAC-pointed penalty; each table flown against every intruder model on the same 20,000 conflicts and 20,000 benign encounters."
kind: table
base_config: config/table/coherent.yaml
overrides: {threads: 1}
vary:
  model.intruder_bank_noise_deg: [0, 5, 10]
  model.nmac_penalty: [0, 2, 5, 10]
seeds: [0]
eval: {encounters: 20000, seed: 12345, min_closing_mps: 5, post_cpa_s: 40, intruders: [straight, random_turn_5deg, random_turn_10deg, manoeuvre, equipped]}
resources: {num_cpus: 1, memory_mb: 4500}
retries: 1
timeout_s: 1800
