"""The C part of servolab: the co-simulation loop (servolab.sim._loop); the rest is in pyproject.toml."""

from setuptools import Extension, setup

setup(ext_modules=[Extension("servolab.sim._loop", ["python/servolab/sim/_loop.c"])])
