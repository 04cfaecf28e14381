# pre-commit hooks of screw (https://pre-commit.com): add to a repository's .pre-commit-config.yaml
#   - repo: <screw's repository>
#     rev: <a tag>
#     hooks:
#       - id: screw-check
- id: screw-check
  name: screw check (URDF and xacro kinematics)
  description: Validate URDF and xacro files with screw check; fails on errors.
  entry: screw check
  language: python
  files: \.(urdf|xacro)$
  require_serial: false
