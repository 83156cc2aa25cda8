"""The ModelStructure of the project's FMUs, from their variable tables (one rule for all five).

Every output is computed at initialisation (the state from the initial-state parameters, the
observations from it), so it is declared initial="calculated" with no start and listed as an
initial unknown (FMI 2.0.5 sections 2.2.7-2.2.8, FMI 3.0 section 2.4.8); its initial
dependencies are left out, which means all knowns. Its dependencies are the inputs it follows
within a communication point (rv6dof.interface.Variable.depends_on, dependenciesKind
"dependent"); dependencies="" is a function of the state alone, no direct feedthrough.
"""

from xml.etree import ElementTree

OUTPUT_INITIAL = "calculated"
"""The `initial` attribute of every output."""


def _dependencies(variable, key: dict) -> dict:
    """The dependencies attributes of an output, its inputs named by `key` (index or value reference)."""
    if not variable.depends_on:
        return {"dependencies": ""}
    return {"dependencies": " ".join(sorted((key[name] for name in variable.depends_on), key=int)),
            "dependenciesKind": " ".join("dependent" for _ in variable.depends_on)}


def fmi2_model_structure(root: ElementTree.Element, variables) -> None:
    """Append ModelStructure (Outputs, InitialUnknowns) to an FMI 2.0 model description whose
    ScalarVariables are `variables`, in that order (index = position + 1)."""
    index = {v.name: str(position + 1) for position, v in enumerate(variables)}
    structure = ElementTree.SubElement(root, "ModelStructure")
    outputs = [v for v in variables if v.causality == "output"]
    listed = ElementTree.SubElement(structure, "Outputs")
    for v in outputs:
        ElementTree.SubElement(listed, "Unknown", {"index": index[v.name], **_dependencies(v, index)})
    initial = ElementTree.SubElement(structure, "InitialUnknowns")
    for v in outputs:
        ElementTree.SubElement(initial, "Unknown", index=index[v.name])


def fmi3_model_structure(root: ElementTree.Element, variables) -> None:
    """Append ModelStructure (Output, InitialUnknown) to an FMI 3.0 model description whose
    value references are the positions in `variables`."""
    reference = {v.name: str(position) for position, v in enumerate(variables)}
    structure = ElementTree.SubElement(root, "ModelStructure")
    outputs = [v for v in variables if v.causality == "output"]
    for v in outputs:
        ElementTree.SubElement(structure, "Output", {"valueReference": reference[v.name],
                                                     **_dependencies(v, reference)})
    for v in outputs:
        ElementTree.SubElement(structure, "InitialUnknown", valueReference=reference[v.name])
