from setuptools import find_packages, setup

package_name = 'rlv_recording'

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
    description=('The RLV bench recording: the recorder (a lockstep peer writing rosbag2'
                 ' MCAP bags), replay, the bag writer and format, message definitions.'),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'recorder = rlv_recording.recorder_node:main',
            'replay = rlv_recording.replay_node:main',
        ],
    },
)
