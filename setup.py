"""Package list for setuptools; everything else is in pyproject.toml.

The repository keeps the generated code in a top-level ``generated/`` folder (``symhyd
codegen`` writes it there), but the wheel ships it as ``symhyd.generated``: a top-level
package named ``generated`` would collide with any other project's.
"""

from setuptools import find_packages, setup

setup(
    packages=[*find_packages(include=["symhyd", "symhyd.*"]), "symhyd.generated"],
    package_dir={"symhyd.generated": "generated"},
)
