from setuptools import find_packages, setup

package_name = 'rlv_example_controller'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='RLV SIL team',
    maintainer_email='gnc-sil@example.com',
    description='An external PD attitude controller for the RLV SIL bench (docs/interface.md).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'pd_controller = rlv_example_controller.pd_controller:main',
        ],
    },
)
