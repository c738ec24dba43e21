site_name: exo2d
site_description: Learn biped / exoskeleton gait control with reinforcement learning
repo_name: exo2d
theme:
  name: material
nav:
  - Home: index.md
  - Reference:
      - The env: reference/env.md
      - The reward: reference/reward.md
      - Activity recognition: reference/har.md
      - Training: reference/training.md
      - The CLI: reference/cli.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
