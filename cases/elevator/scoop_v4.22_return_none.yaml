# A case of the boot scooping study (Table 5-2, docs/elevator_scooping.md): the case-file form of
#   dembody elevator scoop --speed 4.22 --feed return --cohesion none --until-steady --end-time 6
# Run it with: dembody elevator scoop --case cases/elevator/scoop_v4.22_return_none.yaml --out runs/scoop
# Every field of the `scoop:` section is a ScoopSpec field (SI units); options on the command line
# override them. `boot:` changes boot dimensions (docs/elevator_boot.md) by name.
name: scoop_v4.22_return_none
description: 4.22 m/s, 9.15 kg/s fed on the return (down-going) strand, calibrated cohesionless PVC
scoop:
  speed_m_per_s: 4.22
  feed: return
  cohesion: none
  mass_flow_kg_per_s: 9.15     # Table 5-2
  coarse_grain: 2.0            # parcels of 5-12 mm for the 2.5-6 mm PVC (docs/coarse_graining.md)
  end_time_s: 6.0
  until_steady: true
  bucket_mesh: coarse          # 512 triangles; fine: the 2,372-triangle bucket
  friction_convention: dembody
  boot: {}
