"""The works trainsim3d's models, data files and tests are taken from, each listed once.

Docstrings cite them by key in a numpy-style "References" section, one key a line followed by
the equation, table or section used::

    References
    ----------
    CHOU_XIA_2007, eq. 3.
    SHEN_HEDRICK_ELKINS_1983

and running text names the key in the same way (``CHOU_XIA_2007 Table 1``). Data files cite
by author, title and year in their ``[meta]`` block. ``cite(key)`` gives the full reference.

A field the source of an entry does not state is left out rather than guessed: the five papers
the physics follows are described as far as their own texts say (for two of them no authors,
for three no journal or year); the standards are named without an edition where the code does
not depend on one.
"""

from __future__ import annotations

from dataclasses import dataclass

from trainsim3d.errors import unknown_name_error


@dataclass(frozen=True)
class Reference:
    """One work: an article, book, chapter, standard, report or program."""

    key: str
    title: str
    authors: tuple[str, ...] = ()
    journal: str = ""
    volume: str = ""
    issue: str = ""
    pages: str = ""
    year: int | None = None
    publisher: str = ""
    note: str = ""

    def citation(self) -> str:
        """The reference as one line: authors, title, journal volume(issue), pages, year."""
        parts = []
        if self.authors:
            parts.append(", ".join(self.authors))
        parts.append(f'"{self.title}"')
        if self.journal:
            where = self.journal
            if self.volume:
                where += f" {self.volume}"
                if self.issue:
                    where += f"({self.issue})"
            elif self.issue:
                where += f", no. {self.issue}"
            parts.append(where)
        if self.publisher:
            parts.append(self.publisher)
        if self.pages:
            parts.append(f"pp. {self.pages}")
        if self.year is not None:
            parts.append(str(self.year))
        text = ", ".join(parts)
        return f"{text}. {self.note}" if self.note else f"{text}."


_ENTRIES = (
    # ---- the five papers whose formulas and tables the physics follows --------------------
    Reference(
        "CHOU_XIA_2007",
        "Modelling and model validation of heavy-haul trains equipped with electronically "
        "controlled pneumatic brake systems",
        authors=("Chou", "Xia"), journal="Control Engineering Practice", year=2007,
        note="COALink trials (Spoornet, South Africa): the longitudinal model, the GIS and "
             "recorder formats, sampling and damping studies."),
    Reference(
        "TRAIN_TRACK_2016",
        "Establishment and verification of three-dimensional dynamic model for heavy-haul "
        "train-track coupled system",
        journal="Vehicle System Dynamics", volume="54", issue="11", pages="1511-1537",
        year=2016,
        note="Authors not stated in the text used here. Mixed 1-D/3-D model, window-size "
             "study, Daqin 20 000 t braking test, C70 curving test."),
    Reference(
        "PASSENGER_BRAKING",
        "Modeling the interaction of the rolling stock and the track in the emergency braking "
        "mode of a passenger train",
        note="Journal, authors and year not stated in the text used here. Locomotive + 20 "
             "cars in Universal Mechanism: brake-block friction, resistance, braking distance."),
    Reference(
        "CURVING_BRAKING",
        "Assessment of the curving performance of heavy haul trains under braking conditions",
        note="Journal, authors and year not stated in the text used here. 1-D train of 210 "
             "C80 + 2 HXD2 with a 3-D window of three wagons: coupler rotary stop, brake "
             "shoes, traction ratio."),
    Reference(
        "MA_BAOSHEN",
        "Longitudinal surge of 10000-ton heavy-haul trains on the Baoshen Railway: effects of "
        "locomotive consist and adhesion control",
        authors=("Qun Ma", "Wei Wei", "Yuan Yao", "Jiawen Sun"),
        note="Journal and year not stated in the text used here. MT-2 friction draft gear, "
             "elastomer buffer, Polach adhesion, locomotive parameters."),
    # ---- wheel-rail contact -----------------------------------------------------------------
    Reference(
        "KALKER_1990", "Three-dimensional elastic bodies in rolling contact",
        authors=("J. J. Kalker",), publisher="Kluwer Academic Publishers, Dordrecht",
        year=1990, note="Creepage coefficients, Table E.3."),
    Reference(
        "KALKER_1982", "A fast algorithm for the simplified theory of rolling contact",
        authors=("J. J. Kalker",), journal="Vehicle System Dynamics", volume="11",
        pages="1-13", year=1982, note="FASTSIM."),
    Reference(
        "SHEN_HEDRICK_ELKINS_1983",
        "A comparison of alternative creep force models for rail vehicle dynamic analysis",
        authors=("Z. Y. Shen", "J. K. Hedrick", "J. A. Elkins"),
        journal="Vehicle System Dynamics", volume="12", pages="79-83", year=1983),
    Reference(
        "POLACH_1999", "A fast wheel-rail forces calculation computer code",
        authors=("O. Polach",), journal="Vehicle System Dynamics", volume="33",
        issue="Suppl.", pages="728-739", year=1999),
    Reference(
        "POLACH_2005",
        "Creep forces in simulations of traction vehicles running on adhesion limit",
        authors=("O. Polach",), journal="Wear", volume="258", pages="992-1000", year=2005),
    Reference(
        "HUNT_CROSSLEY_1975", "Coefficient of restitution interpreted as damping in "
        "vibroimpact", authors=("K. H. Hunt", "F. R. E. Crossley"),
        journal="Journal of Applied Mechanics", volume="42", pages="440-445", year=1975),
    Reference(
        "MANCHESTER_CONTACT_BENCHMARK", "Comparison of wheel-rail contact codes for railway "
        "vehicle simulation: an introduction to the Manchester Contact Benchmark and initial "
        "results", authors=("P. Shackleton", "S. Iwnicki"), journal="Vehicle System Dynamics",
        volume="46", pages="129-149", year=2008),
    Reference(
        "VOLLEBREGT_CONTACT", "CONTACT: rolling and sliding contact program",
        authors=("E. A. H. Vollebregt",), publisher="Vtech CMCC",
        note="github.com/eve70a/CONTACT, Apache-2.0; ships the Manchester contact benchmark "
             "profiles and reference outputs used by the tests."),
    Reference(
        "WANG_1984", "The track of wheel contact points and the calculation of wheel/rail "
        "geometric contact parameters", authors=("Wang Kai-wen",),
        journal="Journal of Southwest Jiaotong University", issue="1", year=1984),
    Reference(
        "IWNICKI_2006", "Handbook of railway vehicle dynamics", authors=("S. Iwnicki (ed.)",),
        publisher="CRC Press", year=2006),
    Reference(
        "COLE_2006", "Longitudinal train dynamics", authors=("C. Cole",),
        note="Chapter 9 of IWNICKI_2006.", year=2006),
    Reference(
        "SHABANA_2008", "Railroad vehicle dynamics: a computational approach",
        authors=("A. A. Shabana", "K. E. Zaazaa", "H. Sugiyama"), publisher="CRC Press",
        year=2008),
    Reference(
        "GARG_DUKKIPATI_1984", "Dynamics of railway vehicle systems",
        authors=("V. K. Garg", "R. V. Dukkipati"), publisher="Academic Press", year=1984),
    Reference(
        "JOHNSON_1985", "Contact mechanics", authors=("K. L. Johnson",),
        publisher="Cambridge University Press", year=1985),
    Reference(
        "ZHAI_WANG_CAI_2009", "Fundamentals of vehicle-track coupled dynamics",
        authors=("W. M. Zhai", "K. Y. Wang", "C. B. Cai"), journal="Vehicle System Dynamics",
        volume="47", pages="1349-1376", year=2009),
    # ---- track --------------------------------------------------------------------------------
    Reference(
        "ZHAI_WANG_LIN_2004", "Modelling and experiment of railway ballast vibrations",
        authors=("W. M. Zhai", "K. Y. Wang", "J. H. Lin"), journal="Journal of Sound and "
        "Vibration", volume="270", pages="673-683", year=2004),
    Reference(
        "ZHAI_2020", "Vehicle-track coupled dynamics: theory and applications",
        authors=("W. Zhai",), publisher="Springer, Singapore", year=2020),
    Reference(
        "FRA_SPECTRA", "Track geometry spectra of the US Federal Railroad Administration, "
        "classes 1-6",
        note="Power spectral densities of vertical profile, alignment and cross level; the "
             "values used are those tabulated in ZHAI_2020."),
    Reference(
        "SHINOZUKA_JAN_1972", "Digital simulation of random processes and its applications",
        authors=("M. Shinozuka", "C.-M. Jan"), journal="Journal of Sound and Vibration",
        volume="25", issue="1", pages="111-128", year=1972),
    Reference(
        "JENKINS_1974", "The effect of track and vehicle parameters on wheel/rail vertical "
        "dynamic forces", authors=("H. H. Jenkins", "et al."),
        journal="Railway Engineering Journal", year=1974),
    Reference(
        "HETENYI_1946", "Beams on elastic foundation", authors=("M. Hetenyi",),
        publisher="University of Michigan Press", year=1946),
    # ---- standards ------------------------------------------------------------------------------
    Reference(
        "EN_15302", "Railway applications - Method for determining the equivalent conicity",
        note="EN 15302:2008+A1:2010; reference profiles in its Annex D."),
    Reference(
        "UIC_519", "Method for determining the equivalent conicity", publisher="UIC",
        year=2004, note="UIC leaflet 519; the same reference profiles as EN_15302."),
    Reference(
        "EN_14363", "Railway applications - Testing and simulation for the acceptance of "
        "running characteristics of railway vehicles - Running behaviour and stationary tests",
        note="EN 14363:2016."),
    Reference(
        "GB_T_5599", "Specification for dynamic performance assessment and testing verification "
        "of rolling stock", note="Chinese national standard GB/T 5599-2019 (replaced GB "
        "5599-1985)."),
    Reference(
        "CFR_49_213", "Track safety standards", note="US Code of Federal Regulations, title 49, "
        "part 213; section 213.333: automated vehicle-based inspection systems "
        "(vehicle/track interaction limits)."),
    Reference(
        "NADAL_1908", "Théorie de la stabilité des locomotives, part 2: mouvement de lacet",
        authors=("M. J. Nadal",), journal="Annales des Mines", volume="10", pages="232-255",
        year=1908, note="The flange-climb limit."),
    Reference(
        "PRUDHOMME_1967", "La résistance de la voie aux efforts transversaux exercés par le "
        "matériel roulant", authors=("A. Prud'homme",),
        journal="Revue Générale des Chemins de Fer", year=1967, note="The track-shift limit."),
    Reference(
        "EN_13715", "Railway applications - Wheelsets and bogies - Wheels - Tread profile",
        note="EN 13715 (S1002)."),
    Reference(
        "EN_13674_1", "Railway applications - Track - Rail - Part 1: Vignole railway rails 46 "
        "kg/m and above", note="EN 13674-1 (60E1)."),
    Reference(
        "TBT_1407", "TB/T 1407",
        note="Chinese railway standard on train traction calculation (running and curve "
             "resistance of trains)."),
    Reference(
        "TBT_449", "TB/T 449",
        note="Chinese railway standard on the wheel tread profiles of locomotives and cars "
             "(LM tread)."),
    Reference(
        "TBT_2344", "TB/T 2344",
        note="Chinese railway standard on 43-75 kg/m rails (60 kg/m rail, as GB 2585)."),
    Reference(
        "AAR_MSRP", "Manual of standards and recommended practices",
        publisher="Association of American Railroads",
        note="Wheel profiles (M-107/M-208); Section C, M-1001 (freight car design), chapter XI "
             "(wheel L/V limits over 50 ms)."),
    Reference(
        "AREMA_MRE", "Manual for railway engineering",
        publisher="American Railway Engineering and Maintenance-of-Way Association",
        note="Rail sections (136RE)."),
)


_ENTRIES += (
    # ---- statistics -------------------------------------------------------------------------
    Reference(
        "CLOPPER_PEARSON_1934", "The use of confidence or fiducial limits illustrated in the "
        "case of the binomial", authors=("C. J. Clopper", "E. S. Pearson"), journal="Biometrika",
        volume="26", issue="4", pages="404-413", year=1934),
    # ---- control ------------------------------------------------------------------------------
    Reference(
        "FRANKLIN_2019", "Feedback Control of Dynamic Systems",
        authors=("G. F. Franklin", "J. D. Powell", "A. Emami-Naeini"), publisher="Pearson",
        year=2019, note="8th edition; section 4.3, PI control of a first-order plant."),
    # ---- friction -----------------------------------------------------------------------------
    Reference(
        "HAESSIG_FRIEDLAND_1991", "On the modeling and simulation of friction",
        authors=("D. A. Haessig", "B. Friedland"),
        journal="Journal of Dynamic Systems, Measurement, and Control", volume="113",
        issue="3", pages="354-362", year=1991,
        note="Reset-integrator friction model (a stick spring whose extension stops growing "
             "at the friction limit)."),
)


def _index(entries) -> dict[str, Reference]:
    out: dict[str, Reference] = {}
    for entry in entries:
        if entry.key in out:
            raise ValueError(f"trainsim3d.references: key {entry.key} listed twice")
        out[entry.key] = entry
    return out


REFERENCES: dict[str, Reference] = _index(_ENTRIES)
"""Every reference by key."""


def cite(key: str) -> str:
    """The full reference of *key* as one line; an unknown key lists the valid ones."""
    if key not in REFERENCES:
        raise unknown_name_error("reference", key, REFERENCES)
    return REFERENCES[key].citation()


__all__ = ["REFERENCES", "Reference", "cite"]
