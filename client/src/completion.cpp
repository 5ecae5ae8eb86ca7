// SPDX-License-Identifier: MIT
#include "completion.hpp"

#include <sstream>

namespace winnow::client {
namespace {

// "-d --domain" of an option's names, as typed.
std::string flags_of(const CLI::Option& option) {
  std::string out;
  for (const auto& s : option.get_snames()) out += " -" + s;
  for (const auto& l : option.get_lnames()) out += " --" + l;
  return out;
}

std::string options_of(const CLI::App& app) {
  std::string out;
  for (const CLI::Option* o : app.get_options()) {
    if (!o->nonpositional()) continue;
    out += flags_of(*o);
  }
  return out;
}

// The values an option accepts, when a CLI::IsMember check lists them: its description reads
// "{a,b,c}" (CLI11 2.x).
std::string values_of(const CLI::Option& option) {
  const std::string type = option.get_type_name();
  const auto open = type.find('{');
  const auto close = type.find('}', open);
  if (open == std::string::npos || close == std::string::npos) return {};
  std::string values = type.substr(open + 1, close - open - 1);
  for (char& c : values) {
    if (c == ',') c = ' ';
  }
  return values;
}

}  // namespace

std::string bash_completion(const CLI::App& app, const std::string& program) {
  const std::string fn = "_" + program;
  std::ostringstream out;
  std::string names;
  for (const CLI::App* sub : app.get_subcommands({})) names += " " + sub->get_name();
  out << "# bash completion of " << program << ", generated from its command line (" << program
      << " completion bash)\n"
      << fn << "() {\n"
      << "  local cur=${COMP_WORDS[COMP_CWORD]} prev=${COMP_WORDS[COMP_CWORD-1]} sub= i\n"
      << "  for ((i = 1; i < COMP_CWORD; i++)); do\n"
      << "    case ${COMP_WORDS[i]} in\n"
      << "     " << [&] {
           std::string alternatives;
           for (const CLI::App* sub : app.get_subcommands({})) alternatives += (alternatives.empty() ? " " : "|") + sub->get_name();
           return alternatives;
         }()
      << ") sub=${COMP_WORDS[i]}; break ;;\n"
      << "    esac\n"
      << "  done\n"
      << "  local global='" << options_of(app) << " '\n"
      << "  case $sub:$prev in\n";
  // Enumerated values right after their option.
  for (const CLI::App* sub : app.get_subcommands({})) {
    for (const CLI::Option* o : sub->get_options()) {
      const std::string values = values_of(*o);
      if (!o->nonpositional() || values.empty()) continue;
      for (const auto& l : o->get_lnames()) {
        out << "    " << sub->get_name() << ":--" << l << ") COMPREPLY=($(compgen -W '" << values << "' -- \"$cur\")); return ;;\n";
      }
    }
    for (const CLI::Option* o : sub->get_options()) {
      const std::string values = values_of(*o);
      if (o->nonpositional() || values.empty()) continue;  // a positional with listed values
      out << "    " << sub->get_name() << ":" << sub->get_name() << ") COMPREPLY=($(compgen -W '" << values
          << "' -- \"$cur\")); return ;;\n";
    }
  }
  out << "  esac\n"
      << "  case $sub in\n"
      << "    '') COMPREPLY=($(compgen -W '" << names << " $global' -- \"$cur\")) ;;\n";
  for (const CLI::App* sub : app.get_subcommands({})) {
    out << "    " << sub->get_name() << ") [[ $cur == -* ]] && COMPREPLY=($(compgen -W '" << options_of(*sub)
        << " $global' -- \"$cur\")) ;;\n";
  }
  out << "  esac\n"
      << "}\n"
      << "complete -o default -F " << fn << " " << program << "\n";
  return out.str();
}

}  // namespace winnow::client
