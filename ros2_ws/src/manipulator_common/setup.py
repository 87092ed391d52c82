from setuptools import find_packages, setup

package_name = "manipulator_common"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="manipulator developers",
    maintainer_email="dev@example.com",
    description="Node infrastructure of the workspace: parameter tables, the start/stop runtime, "
    "YAML helpers, DDS domain ranges, message definitions.",
    license="Apache-2.0",
)
