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
    description='Run orchestration of the RLV bench: scenarios, the run resolved once, the '
                'runner behind scripts/sil.sh and the composed (one-process) graph.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'sil = rlv_sil.sil_command:main',
            'composed = rlv_sil.composed:composed_main',
        ],
        # Users' own SIL tests: the sil_run fixture (rlv_sil.pytest_plugin).
        'pytest11': ['rlv_sil = rlv_sil.pytest_plugin'],
    },
)
