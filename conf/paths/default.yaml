# runs/ under the working directory unless BOXMAP_RUNS says otherwise
output_dir: ${oc.env:BOXMAP_RUNS,runs}
run_dir: ${paths.output_dir}/${task_name}/${run_name}
ckpt_dir: ${paths.run_dir}/checkpoints
