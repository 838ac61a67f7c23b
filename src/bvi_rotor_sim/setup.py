from glob import glob

from setuptools import find_packages, setup

package_name = 'bvi_rotor_sim'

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
    description='Aeroelastic rotor simulator with free-wake BEM aerodynamics',
    license='Apache-2.0',
    entry_points={'console_scripts': ['bvi_rotor_sim_node = bvi_rotor_sim.node:main', 'bvi_rotor_sim_driver = bvi_rotor_sim.driver:main']},
)
