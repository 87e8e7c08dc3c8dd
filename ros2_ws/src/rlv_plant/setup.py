from glob import glob

from setuptools import find_packages, setup

package_name = 'rlv_plant'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/aero', glob('aero/*.csv')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='RLV SIL team',
    maintainer_email='gnc-sil@example.com',
    description='Reentry vehicle plant for the RLV SIL bench: dynamics, saturation, disturbance, '
                'inertia error.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'plant_node = rlv_plant.plant_node:main',
        ],
    },
)
