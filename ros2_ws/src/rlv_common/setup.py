
from setuptools import find_packages, setup

package_name = 'rlv_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/dds', ['dds/loopback_only.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='RLV SIL team',
    maintainer_email='gnc-sil@example.com',
    description='Topic contract, QoS profiles, parameters and lockstep handshake shared by the '
                'RLV SIL nodes.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
        ],
    },
)
