"""Reasoning questions for Table."""

from affsim.instructions.types import Question as Q

QUESTIONS = {
    "support": (
        Q("I'm setting the table for four; which part gets the plates, forks and glasses?",
          "Laying out dinner for four guests, where on the table do the dishes and cutlery go?"),
        Q("Which part of the table should I protect with a trivet before putting down a hot pot?",
          "Before a sizzling pan is set on the table, which part needs a heat pad?"),
        Q("Where does my laptop rest when I work at this table all afternoon?",
          "Working at this table through the afternoon, what surface holds my laptop?"),
        Q("The kids spilled juice at breakfast; which part of the table needs wiping?",
          "After juice gets knocked over at breakfast, which part of the table do I clean?"),
        Q("I'm doing a thousand-piece jigsaw puzzle; which part of the table will hold the pieces?",
          "Where on this table will all the jigsaw pieces be spread out while I build the puzzle?"),
        Q("Where can I put my elbows on this table while chatting over coffee?",
          "Chatting with a friend over coffee, what part of the table do my elbows rest on?"),
        Q("Which part of the table has to be level so marbles placed on it don't roll off?",
          "For marbles to stay put instead of rolling away, which part of the table must be flat?"),
        Q("Where should a robot set down a cup of tea on this table?",
          "A robot is serving tea; on what part of the table should it place the cup?"),
        Q("Which part of the table bears the weight of a tall stack of textbooks?",
          "A heavy pile of textbooks is sitting on the table; which part is holding it up?"),
        Q("Which part of this table is meant to support the objects placed on it?",
          "What part of the table is built to carry whatever items are put on it?"),
    ),
    "move": (
        Q("I'm sliding this table across the kitchen; which parts scrape the floor?",
          "Shoving the table to the other side of the kitchen, what parts drag along the floor?"),
        Q("Where should I attach felt glides so this table won't scratch the parquet when shifted?",
          "To keep the parquet unscratched when the table is shifted, where do the felt glides "
          "go?"),
        Q("The table screeches every time I drag it toward the window; which part is rubbing the "
          "tiles?",
          "Something squeals against the tiles when I pull the table to the window; which part is "
          "it?"),
        Q("Which part of the table might catch on the edge of the rug as I drag it into the "
          "lounge?",
          "Hauling the table into the living room, what part could snag on the rug's edge?"),
        Q("I want to fit caster wheels so this table rolls; which parts do they screw into?",
          "To make the table roll on wheels, into which parts of it do the casters go?"),
        Q("When I scoot the table a little to the left, which part leaves scuff marks?",
          "Nudging the table slightly leftward, what part of it scuffs the floor?"),
        Q("A robot needs to reposition this table by sliding it; which part stays in contact with "
          "the ground?",
          "As the robot slides the table to a new spot, which part rubs along the floor?"),
        Q("Which part of this table should glide over the floor when I relocate it for a party?",
          "Rearranging for a party, which part of the table needs to slide easily on the floor?"),
        Q("Which part of the table touches the floor and lets it move from place to place?",
          "What part of the table is in contact with the ground as it is moved around?"),
        Q("Before dragging the table onto the deck, which parts should I check so they don't snag "
          "the boards?",
          "Pulling the table out onto the wooden deck, which parts might catch between the "
          "planks?"),
    ),
}
