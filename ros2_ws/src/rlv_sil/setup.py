from glob import glob

from setuptools import find_packages, setup

package_name = 'rlv_sil'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/scenarios', glob('scenarios/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='RLV SIL team',
    maintainer_email='gnc-sil@example.com',
    description='SIL harness for the RLV bench: recorder, scenario runner, replay and reports.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'recorder = rlv_sil.recorder_node:main',
            'sil = rlv_sil.sil_runner:main',
            'replay = rlv_sil.replay_node:main',
            'reproduce = rlv_sil.reproduce_cli:main',
            'bench = rlv_sil.bench:main',
            'composed = rlv_sil.inprocess:composed_main',
            'campaign = rlv_sil.campaign:main',
            'soak = rlv_sil.soak:main',
            'repeat = rlv_sil.repeat:main',
            'law_study = rlv_sil.law_study:main',
        ],
    },
)
