site_name: prescribed
site_description: Prescribed-time attitude control of quadrotor UAVs, in Python
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
nav:
  - Home: index.md
  - Concepts: concepts.md
  - Tutorials:
      - 1. Reproduce the paper: tutorials/01-reproduce.md
      - 2. Your own law: tutorials/02-your-own-law.md
      - 3. Certify a claim: tutorials/03-certify.md
      - 4. What breaks a prescribed-time law: tutorials/04-what-breaks.md
      - 5. From simulation to C: tutorials/05-to-c.md
  - The paper, checked: paper-checked.md
  - The paper, reproduced: reproduction/summary.md
  - Noise trade-off: reproduction/tradeoff/tradeoff.md
  - Controllers compared:
      - Ideal actuator: comparison/ideal/comparison.md
      - Rotors in the loop: comparison/rotors/comparison.md
      - Quaternion plant: comparison/quaternion/comparison.md
  - Large initial attitudes: large-angles/large_angles.md
  - The vehicle as it flies:
      - Flight: flight.md
      - Trajectories and wind: trajectories-and-wind.md
      - Attitude laws in the loop: flight-study/study.md
  - Control rates:
      - d as acceleration: rate-sweep/paper-ts6-accel/rates.md
      - d as torque: rate-sweep/paper-ts6/rates.md
  - Certificates:
      - The paper's claim: certificate/paper-claim-ts6/certificate.md
      - pt-observer's claim: certificate/pt-observer-claim/certificate.md
      - The paper's claim on both plants: certificate/paper-claim-ts6-plants/certificate.md
  - Where does my law stand:
      - The bench: bench.md
      - Every law at its defaults: bench/standard/leaderboard.md
      - Every law tuned alike: bench/tuned/leaderboard.md
      - Attitude laws flying a vehicle: bench/flight/leaderboard.md
      - What the suite says: bench/findings.md
  - Tuning in the browser: studio.md
  - API reference: api.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            extensions: [tools/griffe_public_api.py:PublicAPI]
            docstring_style: numpy
            show_source: false
            members_order: source
            show_root_full_path: false
            show_attribute_values: false
            show_root_heading: true
            heading_level: 3
exclude_docs: |
  make_docs.sh
markdown_extensions:
  - tables
  - toc:
      permalink: true
