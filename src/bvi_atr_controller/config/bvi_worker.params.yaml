# Parameters of the identification workers (python -m bvi_atr_controller.worker_node --ros-args
# --params-file THIS -r __node:=bvi_worker_w1 -p worker_name:=w1); '/**' matches every remapped name.
/**:
  ros__parameters:
    config_file: ""
    config_overrides: ""
    case_file: ""
    plant: rotor
    nice: 10                      # background work: the paced loop takes the cores first
