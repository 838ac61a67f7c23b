from glob import glob

from setuptools import find_packages, setup

package_name = 'bvi_atr_controller'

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
    description='Multicyclic active-twist BVI controller',
    license='Apache-2.0',
    entry_points={'console_scripts': ['bvi_atr_controller_node = bvi_atr_controller.node:main', 'bvi_evaluation_worker = bvi_atr_controller.worker_node:main']},
)
