# Hand design of the dissertation's test elevator (chapter 5.1) by VDI 2324 / Beumer-Wehmeier /
# Dilefeld.  Run:  dembody elevator design cases/elevator/test_elevator_design.yaml
# Add a simulated W_SS:  --simulated-wss cases/elevator/simulated_wss_table_5_3_loaded_cohesionless.json
title: "Test elevator (5.5 m, l_T 0.138 m, 400 mm drums, 89 x 125x106-C), PVC granulate, 4.22 m/s"

elevator:                        # the machine (ElevatorDescription); all values from chapter 5.1
  axis_distance_m: 5.5
  head_drum_diameter_m: 0.4
  tail_drum_diameter_m: 0.4
  belt_thickness_m: 0.005        # r_T = 0.2 + 0.005 = 0.205 m ("drum radius plus belt thickness")
  bucket_pitch_m: 0.138
  bucket_count: 89
  bucket:
    designation: 125x106-C       # Table 2-6 (Wutra Werksnorm C): b 125 mm, e1 106 mm, V_b 0.56 dm^3
  # bucket_mass_kg: not in the text -> estimated from the geometry (1 mm steel sheet box)
  bucket_com_offset_m: 0.053
  belt_speed_m_per_s: 4.22       # Table 5-1 series VIII / Table 5-2 run 13-16

design:                          # design-only inputs (DesignInputs)
  bulk_density_kg_per_m3: 675    # PVC granulate (Table 4-4 / 5-4)
  fill_grade: 0.79               # 0.56 dm^3 * 675 kg/m^3 * 0.79 = 0.299 kg per bucket (Table 5-2: ~0.3 kg)
  traction:
    kind: belt
    belt_type: textile           # xi = 1.2e4 N/m, F_WU = 4 F_Bi
    width_m: 0.15                # ASSUMED (not in the text)
    mass_per_length_kg_per_m: 0.9  # ASSUMED (not in the text)
  take_up_force_per_spindle_N: 900  # 1.8 kN "high pretension" read as the sum of both load cells
  drive_efficiency: 0.85         # ASSUMED
  scooping:
    # The handbook curves are figures, not tables: these two files are PLACEHOLDERS that only
    # show the format. Replace them by values read off Fig. 2-14 (W_SS) and Fig. 2-15 (K).
    wss_curve: wss_curve_PLACEHOLDER.csv
    k_curve: k_curve_PLACEHOLDER.csv
    design_basis: eq28
  scooping_work:                 # Eq. 25-27 per bucket
    resting_mass_factor: 1.5     # m2 = 1.5 m0 (Eq. 25, after [3])
    friction_work_J: 0.0         # not known
    lift_conveyed_m: 0.205       # ASSUMED: m21 lifted from the drum bottom to the axis height (r_T)
    lift_displaced_m: 0.1        # ASSUMED
    scooping_path_m: 0.6         # ASSUMED scooping path s' of the triangle of Fig. 2-13
