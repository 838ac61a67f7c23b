from glob import glob

from setuptools import find_packages, setup

package_name = 'bvi_acoustics'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='BVI team',
    maintainer_email='dev@bvi-rotor.org',
    description='Ffowcs Williams-Hawkings Formulation 1A acoustics and BPF spectra',
    license='Apache-2.0',
    entry_points={'console_scripts': ['bvi_acoustics_node = bvi_acoustics.node:main', 'bvi_acoustics_driver = bvi_acoustics.driver:main']},
)
