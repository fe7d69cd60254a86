# bash completion for delta-sim: subcommands, each subcommand's options, the values of the options
# that take a fixed set, the config keys of --set (from `delta-sim help keys`, the schema's list),
# nothing for numbers, and file names by what each subcommand reads (configs *.json, logs *.csv).
# Installed as share/bash-completion/completions/delta-sim (bash-completion loads it on first use);
# or source it from ~/.bashrc. scripts/test_completion.sh checks it against the program's --help.

_delta_sim_options() {
  case $1 in
    run)         echo "--help -h --set --out --quiet -q --wait" ;;
    identify)    echo "--help -h --set --config --default-mechanism --recording --validate --friction --from --to --split-tolerance --loss --out
                       --strict --estimate-derivatives --sg-half-width --sg-order --torque-hold --coulomb-velocity --quiet -q" ;;
    validate)    echo "--help -h --set" ;;
    export-mjcf) echo "--help -h --out -o --set" ;;
    workspace)   echo "--help -h --set --grid --step --low --high --slice --force --joint-range --jobs -j --out --quiet -q" ;;
    excite)      echo "--help -h --set --harmonics --period --criterion --seed --starts --evaluations --out --quiet -q" ;;
    sweep)       echo "--help -h --jobs -j --shard --out --point --merge --quiet -q --wait" ;;
    plot)        echo "--help -h --out --format --size --font --dpi --title --no-title --keep-script --metric --x --y --by --log --quiet -q" ;;
    transparency) echo "--help -h --set --axis --amplitude --band --frequencies --free-amplitude --no-compare --jobs -j --out --quiet -q" ;;
  esac
}

# Files ending in one of the extensions (a space-separated list), and folders to descend into.
_delta_sim_files() {
  local cur=$1 extension
  shift
  local IFS=$'\n'
  COMPREPLY=()
  for extension in "$@"; do
    COMPREPLY+=($(compgen -f -X "!*.$extension" -- "$cur"))
  done
  COMPREPLY+=($(compgen -d -- "$cur"))
  compopt -o filenames 2>/dev/null
}

_delta_sim() {
  local cur=${COMP_WORDS[COMP_CWORD]} prev=${COMP_WORDS[COMP_CWORD - 1]}
  local command="" i
  for ((i = 1; i < COMP_CWORD; i++)); do
    case ${COMP_WORDS[i]} in
      run | identify | validate | export-mjcf | excite | workspace | sweep | plot | transparency | help) command=${COMP_WORDS[i]}; break ;;
    esac
  done
  if [ -z "$command" ]; then
    COMPREPLY=($(compgen -W "run identify validate export-mjcf excite workspace sweep plot transparency help --help -h --version" -- "$cur"))
    return
  fi
  if [ "$command" = help ]; then
    [ "$prev" = help ] && COMPREPLY=($(compgen -W "run identify validate export-mjcf excite workspace sweep plot transparency keys" -- "$cur"))
    return
  fi

  # The value of an option.
  case $command:$prev in
    plot:--format)  COMPREPLY=($(compgen -W "png svg pdf eps" -- "$cur")); return ;;
    plot:--log)     COMPREPLY=($(compgen -W "x y xy c xc yc xyc" -- "$cur")); return ;;
    plot:--metric)  COMPREPLY=($(compgen -W "rms_m max_m settled_rms_m settled_max_m max_abs_torque_Nm1 max_abs_torque_Nm2
                                            max_abs_torque_Nm3 wall_time_s" -- "$cur")); return ;;
    identify:--loss) COMPREPLY=($(compgen -W "none huber: cauchy:" -- "$cur")); compopt -o nospace 2>/dev/null; return ;;
    transparency:--axis) COMPREPLY=($(compgen -W "x y z" -- "$cur")); return ;;
    excite:--criterion) COMPREPLY=($(compgen -W "cond logdet split" -- "$cur")); return ;;
    excite:--out)   _delta_sim_files "$cur" json; return ;;
    identify:--config | identify:--recording) _delta_sim_files "$cur" json; return ;;
    identify:--validate) _delta_sim_files "$cur" csv gz; return ;;
    export-mjcf:--out | export-mjcf:-o) _delta_sim_files "$cur" xml; return ;;
    *:--out)        COMPREPLY=($(compgen -d -- "$cur")); compopt -o filenames 2>/dev/null
                    [ "$command" = identify ] && _delta_sim_files "$cur" json
                    return ;;
    *:--set)        # KEY=VALUE: the config's keys, each with its `=`; then the value is the user's
                    [[ $cur == *=* ]] && return
                    COMPREPLY=($(compgen -W "$("${COMP_WORDS[0]}" help keys 2>/dev/null | awk '{ print $1 "=" }')" -- "$cur"))
                    compopt -o nospace 2>/dev/null
                    return ;;
    *:--from | *:--to | *:--split-tolerance | *:--sg-half-width | *:--sg-order | *:--torque-hold | *:--coulomb-velocity | \
    *:--jobs | *:-j | *:--shard | *:--size | *:--x | *:--y | *:--harmonics | *:--period | *:--seed | *:--starts | \
    *:--evaluations | *:--grid | *:--step | *:--low | *:--high | *:--joint-range | *:--slice | *:--force | \
    *:--amplitude | *:--band | *:--frequencies | *:--free-amplitude)
                    return ;;  # a value the user types
  esac

  if [[ $cur == -* ]]; then
    COMPREPLY=($(compgen -W "$(_delta_sim_options "$command")" -- "$cur"))
    return
  fi
  # The positional arguments.
  case $command in
    run | validate | export-mjcf | excite | workspace | sweep | transparency) _delta_sim_files "$cur" json ;;
    identify) _delta_sim_files "$cur" csv gz ;;
    plot)     _delta_sim_files "$cur" csv gz json ;;
  esac
}

complete -F _delta_sim delta-sim
