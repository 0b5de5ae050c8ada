# Local execution (the default profile): `snakemake --profile workflow/profiles/local`.
# Keys are Snakemake's long command-line options.
cores: 2                      # override with --cores N (make run passes CORES, default 2)
keep-going: true              # a broken scene job does not stop the others
rerun-incomplete: true        # outputs of a killed run are recomputed, never taken as finished
printshellcmds: false
show-failed-logs: true
latency-wait: 5
default-resources:
  - mem_mb=1000
  - runtime=30
  - disk_mb=1000              # fixed: Snakemake's input-size default warns when the report is made
