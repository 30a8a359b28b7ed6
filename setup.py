"""Builds the compiled part of the Python module with the project's CMake (the
same targets as the `granular` CLI) and installs it inside the package."""
import os
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = os.path.dirname(os.path.abspath(__file__))


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build_dir = os.path.join(HERE, "build", "python-install")
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 1))
        subprocess.run(["cmake", "-S", HERE, "-B", build_dir, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
                        "-DGRANULAR_BUILD_TESTS=OFF", "-DGRANULAR_BUILD_BENCHMARKS=OFF", "-DGRANULAR_PYTHON=ON",
                        f"-DPython3_EXECUTABLE={sys.executable}"], check=True)
        subprocess.run(["cmake", "--build", build_dir, "--target", "_granular", "-j", jobs], check=True)
        built = os.path.join(build_dir, "python", "granular")
        so = [f for f in os.listdir(built) if f.startswith("_granular") and f.endswith(".so")]
        if len(so) != 1:
            raise RuntimeError(f"expected one _granular*.so in {built}, found {so}")
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(os.path.join(built, so[0]), target)


setup(
    packages=["granular"],
    package_dir={"": "python"},
    ext_modules=[CMakeExtension("granular._granular")],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
)
