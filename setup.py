"""Python packages of tiago_routine for catkin_python_setup(): the routine, the MuJoCo bridge and
the tests' oracles and doubles."""

from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(
    **generate_distutils_setup(
        packages=[
            "tiago_routine",
            "tiago_routine.nodes",
            "tiago_routine.operations",
            "tiago_routine.models",
            "tiago_routine.util",
            "tiago_routine.adapters",
            "sim_bridge",
            "test_support",
        ],
        package_dir={
            "tiago_routine": "src/tiago_routine",
            "sim_bridge": "sim_bridge",
            "test_support": "test_support",
        },
    )
)
