from setuptools import find_packages, setup

package_name = 'rlv_experiments'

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
    description=('Experiment drivers of the RLV bench: Monte Carlo campaigns on Dask, so'
                 'ak, consecutive runs, the bench, the law study and the paper reproduction.'),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'campaign = rlv_experiments.campaign:main',
            'engine_bench = rlv_experiments.engine_bench:main',
            'soak = rlv_experiments.soak:main',
            'repeat = rlv_experiments.repeat:main',
            'bench = rlv_experiments.bench:main',
            'profile = rlv_experiments.graph_profile:main',
            'law_study = rlv_experiments.law_study:main',
            'reproduce = rlv_experiments.reproduction:main',
            'robustness = rlv_experiments.robustness:main',
            'margins = rlv_experiments.margins:main',
            'margins_document = rlv_experiments.margins_document:main',
            'baselines = rlv_experiments.baselines:main',
        ],
    },
)
