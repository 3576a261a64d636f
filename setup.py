"""Package discovery for setuptools (the rest of the project is in pyproject.toml).

``[tool.setuptools.packages.find]`` names packages after the folders they sit in, so it cannot
also ship the top-level ``urdf/`` folder as the package ``rotto_dyn.urdf``; here every package
under rotto_dyn/, ballistic/ and walking/ is found, and that one is added by name.
"""

from setuptools import find_packages, setup

setup(
    packages=[
        *find_packages(
            include=["rotto_dyn", "rotto_dyn.*", "ballistic", "ballistic.*", "walking", "walking.*"]
        ),
        "rotto_dyn.urdf",
    ]
)
