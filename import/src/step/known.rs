//! Which entity types the STEP reader reads, which it may leave alone (they carry no geometry:
//! products, contexts, units, presentation, PMI), and so which instances of a file are
//! geometry it does not read: those are counted per type and warned about once per type.

use std::collections::BTreeMap;

use super::part21::Exchange;

/// Types the reader interprets, and the supertypes their complex instances list
/// (ISO 10303-42 geometry and topology, ISO 10303-43 representations, AP203/AP214/AP242
/// assembly structure).
const READ: &[&str] = &[
    "ADVANCED_FACE",
    "AXIS1_PLACEMENT",
    "AXIS2_PLACEMENT_2D",
    "AXIS2_PLACEMENT_3D",
    "BEZIER_CURVE",
    "BEZIER_SURFACE",
    "BOUNDED_CURVE",
    "BOUNDED_SURFACE",
    "BOUNDED_SURFACE_CURVE",
    "BREP_WITH_VOIDS",
    "B_SPLINE_CURVE",
    "B_SPLINE_CURVE_WITH_KNOTS",
    "B_SPLINE_SURFACE",
    "B_SPLINE_SURFACE_WITH_KNOTS",
    "CARTESIAN_POINT",
    "CIRCLE",
    "CLOSED_SHELL",
    "CONIC",
    "CONICAL_SURFACE",
    "CONNECTED_FACE_SET",
    "CURVE",
    "CYLINDRICAL_SURFACE",
    "DEGENERATE_TOROIDAL_SURFACE",
    "DIRECTION",
    "EDGE",
    "EDGE_CURVE",
    "EDGE_LOOP",
    "ELEMENTARY_SURFACE",
    "ELLIPSE",
    "FACE",
    "FACE_BASED_SURFACE_MODEL",
    "FACE_BOUND",
    "FACE_OUTER_BOUND",
    "FACE_SURFACE",
    "GEOMETRIC_REPRESENTATION_ITEM",
    "INTERSECTION_CURVE",
    "LINE",
    "LOOP",
    "MANIFOLD_SOLID_BREP",
    "MAPPED_ITEM",
    "OFFSET_SURFACE",
    "OPEN_SHELL",
    "ORIENTED_CLOSED_SHELL",
    "ORIENTED_EDGE",
    "ORIENTED_OPEN_SHELL",
    "PATH",
    "PCURVE",
    "PLACEMENT",
    "PLANE",
    "POINT",
    "QUASI_UNIFORM_CURVE",
    "QUASI_UNIFORM_SURFACE",
    "RATIONAL_B_SPLINE_CURVE",
    "RATIONAL_B_SPLINE_SURFACE",
    "REPRESENTATION_ITEM",
    "SEAM_CURVE",
    "SHELL_BASED_SURFACE_MODEL",
    "SOLID_MODEL",
    "SPHERICAL_SURFACE",
    "SURFACE",
    "SURFACE_CURVE",
    "SURFACE_OF_LINEAR_EXTRUSION",
    "SURFACE_OF_REVOLUTION",
    "SWEPT_SURFACE",
    "TOPOLOGICAL_REPRESENTATION_ITEM",
    "TOROIDAL_SURFACE",
    "TRIMMED_CURVE",
    "UNIFORM_CURVE",
    "UNIFORM_SURFACE",
    "VECTOR",
    "VERTEX",
    "VERTEX_LOOP",
    "VERTEX_POINT",
    "ITEM_DEFINED_TRANSFORMATION",
];

/// Non-geometric types by exact name.
const QUIET: &[&str] = &[
    "ADDRESS",
    "CALENDAR_DATE",
    "COLOUR",
    "COLOUR_RGB",
    "COLOUR_SPECIFICATION",
    "COORDINATED_UNIVERSAL_TIME_OFFSET",
    "DATE",
    "DATE_AND_TIME",
    "DIMENSIONAL_EXPONENTS",
    "FUNCTIONALLY_DEFINED_TRANSFORMATION",
    "INVISIBILITY",
    "LOCAL_TIME",
    "ORGANIZATION",
    "ORGANIZATIONAL_ADDRESS",
    "PERSON",
    "PERSONAL_ADDRESS",
    "SHAPE_ASPECT",
    "STYLED_ITEM",
    "OVER_RIDING_STYLED_ITEM",
    "ANNOTATION_OCCURRENCE",
];

/// Non-geometric types by a part of their name (units and measures, contexts, the product
/// structure, people and approvals, presentation styles, representations themselves (their
/// items are judged on their own), properties, PMI).
const QUIET_PARTS: &[&str] = &[
    "_UNIT",
    "MEASURE",
    "CONTEXT",
    "PRODUCT",
    "APPLICATION_",
    "APPROVAL",
    "PERSON_",
    "ORGANIZATION_",
    "DATE_",
    "_DATE",
    "SECURITY_CLASSIFICATION",
    "CC_DESIGN_",
    "DOCUMENT",
    "_ASSIGNMENT",
    "_ROLE",
    "RELATIONSHIP",
    "REPRESENTATION",
    "_USAGE",
    "OCCURRENCE",
    "STYLE",
    "PRESENTATION",
    "DRAUGHTING",
    "COLOUR",
    "PRE_DEFINED_",
    "_ATTRIBUTE",
    "PROPERTY",
    "IDENTIFICATION",
    "DATUM",
    "TOLERANCE",
    "DIMENSION",
    "ANNOTATION",
    "CAMERA",
    "VIEW_VOLUME",
    "PLANAR_BOX",
    "PLANAR_EXTENT",
    "ACTION",
    "CERTIFICATION",
    "CONTRACT",
    "EFFECTIVITY",
    "MATERIAL_DESIGNATION",
    "GROUP",
    "CLASSIFICATION",
    "TEXT_LITERAL",
];

/// Whether the reader reads or may leave alone records of type `name`.
pub fn known(name: &str) -> bool {
    READ.contains(&name) || QUIET.contains(&name) || QUIET_PARTS.iter().any(|p| name.contains(p))
}

/// An unread geometric type: how many instances carry it, and the first one's `#N` and line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Unread {
    pub count: usize,
    pub first: u64,
    pub line: usize,
}

/// The file's instances of types that are neither read nor known to carry no geometry, by
/// type (a complex instance counts under each such type it lists).
pub fn unread(x: &Exchange) -> BTreeMap<String, Unread> {
    let mut out: BTreeMap<String, Unread> = BTreeMap::new();
    for inst in &x.instances {
        for r in &inst.records {
            if known(&r.name) {
                continue;
            }
            out.entry(r.name.clone()).or_insert(Unread { count: 0, first: inst.id, line: inst.line }).count += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geometry_is_counted_and_the_rest_is_quiet() {
        let text = "ISO-10303-21;\nDATA;\n#1=RECTANGULAR_TRIMMED_SURFACE('',#9,0.,1.,0.,1.,.T.,.T.);\n#2=PRODUCT('a','b','',(#3));\n\
            #3=PRODUCT_CONTEXT('',#4,'mechanical');\n#4=APPLICATION_CONTEXT('');\n#5=RECTANGULAR_TRIMMED_SURFACE('',#9,0.,2.,0.,1.,.T.,.T.);\n\
            #6=(NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) LENGTH_UNIT());\n#7=POLYLINE('',(#8,#8));\n\
            #8=CARTESIAN_POINT('',(0.,0.,0.));\n#9=PLANE('',#10);\n#10=COLOUR_RGB('',1.,0.,0.);\n\
            #11=MECHANICAL_DESIGN_GEOMETRIC_PRESENTATION_REPRESENTATION('',(),#12);\n\
            #12=(GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNIT_ASSIGNED_CONTEXT((#6)) REPRESENTATION_CONTEXT('',''));\n\
            #13=(BOUNDED_SURFACE() CURVE_BOUNDED_SURFACE('',#9,(),.F.) SURFACE());\nENDSEC;\nEND-ISO-10303-21;\n";
        let x = super::super::part21::parse(text.as_bytes()).expect("parses");
        let u = unread(&x);
        let got: Vec<(&str, usize, u64, usize)> =
            u.iter().map(|(k, v)| (k.as_str(), v.count, v.first, v.line)).collect();
        assert_eq!(
            got,
            [("CURVE_BOUNDED_SURFACE", 1, 13, 15), ("POLYLINE", 1, 7, 9), ("RECTANGULAR_TRIMMED_SURFACE", 2, 1, 3)]
        );
    }
}
