from glob import glob

from setuptools import setup

# Metadata, packages and console scripts are in setup.cfg; the ament index and data files colcon installs are here.
setup(data_files=[('share/ament_index/resource_index/packages', ['resource/bvi_atr_controller']), ('share/bvi_atr_controller', ['package.xml']), ('share/bvi_atr_controller/config', glob('config/*.yaml'))])
