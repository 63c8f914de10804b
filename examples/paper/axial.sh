#!/usr/bin/env bash
# model.axial (docs/model.md sect. 10) on the paper's studies: each study's decisive cases under the
# local (the paper's), immovable and free axial conditions, the quasi-static 3rd-critical thresholds,
# and the Fig 38 boundary at 4 and 6 g under each.  Tables in docs/paper-reproduction.md.
set -euo pipefail
out=runs/paper/axial
case=cases/paper_table2.toml
table() { python3 examples/paper/summary_table.py "$1"; }
conditions=model.axial=local,immovable,free

rotorsweep sweep $case -o $out/3.2 --jobs 2 --set unbalance.0.mass=6e-3 --vary $conditions   # 3.2, 6 g
rotorsweep sweep $case -o $out/3.3 --jobs 2 --set unbalance.0.mass=20e-3 --set unbalance.0.eccentricity=5e-3 \
    --vary $conditions                                                                             # 3.3, 5 mm
rotorsweep sweep $case -o $out/3.4 --jobs 2 --set unbalance.0.mass=6e-3 --set drive.torque=0.2 \
    --vary $conditions                                                                             # 3.4, alpha = 100
rotorsweep sweep $case -o $out/3.5 --jobs 2 --set unbalance.0.node=1 --vary $conditions           # 3.5, node 1
rotorsweep sweep $case -o $out/3.6 --jobs 2 --set unbalance.0.mass=4.2e-3 --vary $conditions      # 3.6, order 4
for s in 3.2 3.3 3.4 3.5 3.6; do echo "$s"; table $out/$s/summary.csv; done

python3 examples/paper/axial_thresholds.py

for axial in local immovable free; do
    rotorsweep boundary $case --critical 3 --vary unbalance.0.mass=4e-3,6e-3 --set model.axial=$axial \
        --search drive.torque=0.06:0.41 --tol 0.005 -o $out/fig38_$axial --jobs 2
    cat $out/fig38_$axial/boundary.csv
done
